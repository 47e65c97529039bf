"""ament_python packaging of msv_planner (installable with pip or colcon).

Name, version, dependencies and console scripts are in pyproject.toml. This file adds what only
setup.py can say: the package data and the ament layout (``data_files``: the package marker in the
ament index and ``share/msv_planner``), which colcon and ``get_package_share_directory`` need.
"""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "msv_planner"

setup(
    license="Apache-2.0",  # not in pyproject: an SPDX string there needs setuptools >= 77
    packages=find_packages(exclude=["test", "test.*"]),
    package_data={
        "msv_planner": ["config/*.yaml", "config/scenes/*.yaml"],
        "msv_planner.systems": ["data/*.urdf", "data/*.srdf"],
    },
    include_package_data=False,
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", sorted(glob("config/*.yaml"))),
        (f"share/{PACKAGE}/config/scenes", sorted(glob("config/scenes/*.yaml"))),
        (f"share/{PACKAGE}/urdf", sorted(glob("msv_planner/systems/data/*.urdf"))),
    ],
    zip_safe=False,
)
