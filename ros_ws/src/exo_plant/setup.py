"""Packaging for exo_plant (ament_python)."""

from setuptools import find_packages, setup

PACKAGE = "exo_plant"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
    ],
    package_data={PACKAGE: ["py.typed", "data/*"]},
    install_requires=["setuptools"],
    # colcon test picks its pytest step from this (the tests live in test/, not installed)
    extras_require={"test": ["pytest"]},
    zip_safe=False,
    maintainer="exostack developers",
    maintainer_email="exostack@example.com",
    description="Plant nodes integrating exoskeleton gait models in lockstep simulated time.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "plant = exo_plant.executables:plant",
            "perturbation = exo_plant.executables:perturbation",
        ],
        # The project's own models, found as any other package's are (exo_plant.registry).
        "exostack.models": [
            f"{model} = exo_plant.builtin:{model.upper()}"
            for model in ("ssp4", "leg7", "walker9", "prosthesis3")
        ],
    },
)
