"""Packaging for exo_controllers (ament_python)."""

from setuptools import find_packages, setup

PACKAGE = "exo_controllers"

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
    description=(
        "Swappable joint-effort controllers (gain-scheduled LQR, PD, feedback-linearized LQR, "
        "PID, computed torque, sliding mode, impedance, periodic LQR) for exostack."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "lqr = exo_controllers.executables:lqr",
            "pd = exo_controllers.executables:pd",
            "fl_lqr = exo_controllers.executables:fl_lqr",
            "pid = exo_controllers.executables:pid",
            "ctc = exo_controllers.executables:ctc",
            "smc = exo_controllers.executables:smc",
            "impedance = exo_controllers.executables:impedance",
            "periodic_lqr = exo_controllers.executables:periodic_lqr",
            # any law, the one the node's name names (ros2 run ... -r __node:=NAME)
            "controller = exo_controllers.executables:controller",
        ],
        # The project's own laws, found as any other package's are (exo_controllers.registry).
        "exostack.laws": [
            f"{law} = exo_controllers.builtin:{law.upper()}"
            for law in ("lqr", "pd", "fl_lqr", "pid", "ctc", "smc", "impedance", "periodic_lqr")
        ],
    },
)
