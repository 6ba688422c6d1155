"""An outside controller for exostack (ament_python): rclpy and sensor_msgs only."""

from setuptools import setup

PACKAGE = "track_reference"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=[PACKAGE],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", ["config/ssp4.yaml", "config/leg7.yaml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="exostack developers",
    maintainer_email="exostack@example.com",
    description="A PD controller on the plant's /reference, written against the topics alone.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["track = track_reference.node:main"]},
)
