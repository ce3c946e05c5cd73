from glob import glob

from setuptools import find_packages, setup

package_name = "paddy_drivers"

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
    description="Hardware-facing nodes of the tractor (vehicle-command watchdog)",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "cmd_watchdog = paddy_drivers.cmd_watchdog_node:main",
            "ellipse = paddy_drivers.ellipse_node:main",
            "eps = paddy_drivers.eps_node:main",
            "throttle = paddy_drivers.throttle_node:main",
        ],
    },
)
