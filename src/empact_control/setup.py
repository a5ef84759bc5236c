"""Build script: a ROS 2 ament_python package that also installs with pip."""

from setuptools import find_packages, setup

PACKAGE = "empact_control"

setup(
    name=PACKAGE,
    version="0.1.0",
    description="Ratio, secondary-velocity and slip controllers (K1, K2, K3), estimator, identification and design toolkit.",
    packages=find_packages(include=[PACKAGE, PACKAGE + ".*"]),
    package_data={PACKAGE: ["py.typed", "**/*.yaml", "**/*.csv"]},
    include_package_data=True,
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
    ],
    python_requires=">=3.11",
    zip_safe=False,
    entry_points={
        "console_scripts": [
            "ratio_controller = empact_control.nodes.ratio_controller:main",
            "velocity_controller = empact_control.nodes.velocity_controller:main",
            "slip_controller = empact_control.nodes.slip_controller:main"
        ],
    },
)
