from glob import glob

from setuptools import find_packages, setup

package_name = "paddy_tracker"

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
    description="Path tracker: route following from GNSS/INS pose",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "tracker = paddy_tracker.tracker_node:main",
        ],
    },
)
