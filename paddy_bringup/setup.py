from glob import glob

from setuptools import find_packages, setup

package_name = "paddy_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/launch", glob("launch/*.launch.yaml")),
        (f"share/{package_name}/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Paddy developers",
    maintainer_email="paddy-dev@example.com",
    description="Launch files, launcher and demo of the Paddy node graph",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "launch = paddy_bringup.launcher:main",
            "container = paddy_bringup.container:main",
            "demo = paddy_bringup.demo:main",
        ],
    },
)
