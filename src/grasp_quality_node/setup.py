"""ament_python package: the core library grasp_quality and the ROS layer grasp_quality_node."""

import os
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "grasp_quality_node"
# The repository's config/ (materials table, node parameters, experiment presets) is installed
# into this package's share directory so that nodes find it through the ament index. It is
# reached through the package's own `config` symlink (to ../../config): a path leaving the
# package would make `colcon build --symlink-install` put its links outside build/ (into the
# workspace's own config/, replacing a user's file there).
CONFIG = "config"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=["grasp_quality", "grasp_quality.*", PACKAGE, PACKAGE + ".*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/launch", glob("launch/*")),
        ("share/" + PACKAGE + "/rviz", glob("rviz/*.rviz")),
        (
            "share/" + PACKAGE + "/config",
            sorted(glob(os.path.join(CONFIG, "*.yaml")) + glob(os.path.join(CONFIG, "*.xml"))),
        ),
    ],
    install_requires=["setuptools"],
    # colcon test runs pytest on test/ (one test that runs the repository suite)
    tests_require=["pytest"],
    extras_require={"test": ["pytest"]},
    zip_safe=True,
    maintainer="grasp quality suite",
    maintainer_email="grasp-quality@example.org",
    description="Grasp quality analysis (Miller & Allen 1999) as ROS 2 nodes over a ROS-free core.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "grasp_analyzer = grasp_quality_node.startup:grasp_analyzer",
            "grasp_search = grasp_quality_node.startup:grasp_search",
            "grasp_search_server = grasp_quality_node.startup:grasp_search_server",
            "evaluate_grasp = grasp_quality_node.call:main",
        ],
    },
)
