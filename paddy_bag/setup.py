from glob import glob

from setuptools import find_packages, setup

package_name = "paddy_bag"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Paddy developers",
    maintainer_email="paddy-dev@example.com",
    description="Recording the graph to rosbag2 MCAP bags and replaying them",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "recorder = paddy_bag.recorder_node:main",
            "player = paddy_bag.player_node:main",
        ],
    },
)
