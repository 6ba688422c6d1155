"""Packaging for exo_core (ament_python)."""

from setuptools import find_packages, setup

PACKAGE = "exo_core"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
    ],
    package_data={PACKAGE: ["py.typed", "ros/fastdds_profile.xml"]},
    install_requires=["setuptools"],
    # colcon test picks its pytest step from this (the tests live in test/, not installed)
    extras_require={"test": ["pytest"]},
    zip_safe=False,
    maintainer="exostack developers",
    maintainer_email="exostack@example.com",
    description="The shared core of exostack.",
    license="Apache-2.0",
)
