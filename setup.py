"""ament_python package definition (colcon on ROS 2 Jazzy) that also installs with pip."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "drill_twin"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=[PACKAGE, f"{PACKAGE}.*"]),
    package_data={f"{PACKAGE}.live": ["fastdds_profile.xml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/foxglove", glob("docs/foxglove/*.json")),
        (f"share/{PACKAGE}/scenarios/standard", glob("scenarios/standard/*.yaml")),
        (f"share/{PACKAGE}/scenarios/axial", glob("scenarios/axial/*.yaml")),
    ],
    install_requires=["setuptools", "numpy", "PyYAML"],
    extras_require={
        "fast": ["numba"],
        "cluster": ["dask", "distributed"],
        "record": ["mcap", "mcap-ros2-support"],
        "plots": ["matplotlib"],
        "live": ["foxglove-sdk"],
        "test": ["pytest"],     # colcon test picks pytest from this extra
    },
    zip_safe=True,
    maintainer="drill_twin developers",
    maintainer_email="drill_twin@example.com",
    description="ROS 2 digital twin of drill-string torsional (stick-slip) dynamics",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "drill-twin = drill_twin.cli.main:main",
            "simulator_node = drill_twin.ros.nodes.simulator_node:main",
            "controller_node = drill_twin.ros.nodes.controller_node:main",
            "recorder_node = drill_twin.ros.nodes.recorder_node:main",
            "observer_node = drill_twin.ros.nodes.observer_node:main",
        ],
    },
)
