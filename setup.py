"""ament_python packaging of msv_planner (installable with pip or colcon)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "msv_planner"

setup(
    name=PACKAGE,
    version="0.1.0",
    description="Motion planning with the minimum swept-volume metric, and its ROS 2 node.",
    license="Apache-2.0",
    python_requires=">=3.11",
    packages=find_packages(exclude=["test", "test.*"]),
    package_data={"msv_planner.systems": ["data/*.urdf"]},
    include_package_data=False,
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", sorted(glob("config/*.yaml"))),
        (f"share/{PACKAGE}/config/scenes", sorted(glob("config/scenes/*.yaml"))),
        (f"share/{PACKAGE}/urdf", sorted(glob("msv_planner/systems/data/*.urdf"))),
    ],
    zip_safe=False,
    entry_points={
        "console_scripts": [
            "msv_planner_node = msv_planner.ros.node:main",
            "msv_planner_demo = msv_planner.ros.demo:main",
        ],
    },
)
