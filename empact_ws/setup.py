"""Build script: a ROS 2 ament_python package that also installs with pip."""

from setuptools import find_packages, setup

PACKAGE = "empact_ws"

setup(
    name=PACKAGE,
    version="0.1.0",
    description="Graph bring-up, the empact CLI, bag recorder and player, efficiency analysis and report, scenarios and parameter sets.",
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
            "empact = empact_ws.cli:main"
        ],
    },
)
