"""Build script: a ROS 2 ament_python package that also installs with pip."""

from setuptools import find_packages, setup

PACKAGE = "empact_msgs_py"

setup(
    name=PACKAGE,
    version="0.1.0",
    description="The Empact CVT message contract: topic names, QoS, typed SI messages <-> common_interfaces.",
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

        ],
    },
)
