"""Packaging for exo_bringup (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "exo_bringup"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", sorted(glob("config/*.yaml"))),
        ("share/" + PACKAGE + "/config/foxglove", sorted(glob("config/foxglove/*.json"))),
        ("share/" + PACKAGE + "/launch", sorted(glob("launch/*.launch.py"))),
    ],
    package_data={PACKAGE: ["py.typed"]},
    install_requires=["setuptools"],
    # colcon test picks its pytest step from this (the tests live in test/, not installed)
    extras_require={"test": ["pytest"]},
    zip_safe=False,
    maintainer="exostack developers",
    maintainer_email="exostack@example.com",
    description="Scenarios of exostack runs, the graph they make, launch files and exo.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["exo = exo_bringup.cli:main"]},
)
