"""The packages are layers: no import runs from a lower one to a higher one, cores stay pure.

Read from the sources (``ast``), so it holds for every module, imported by a test or not, and
each package's ``package.xml`` declares what its code imports.
"""

from __future__ import annotations

import ast
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2]
# What each package may import, of the project's packages.
ALLOWED: dict[str, set[str]] = {
    "exo_core": set(),
    "exo_plant": {"exo_core"},
    "exo_controllers": {"exo_core", "exo_plant"},
    "exo_bag": {"exo_core"},
    "exo_scoring": {"exo_core", "exo_plant", "exo_controllers", "exo_bag"},
    "exo_sim": {"exo_core", "exo_plant", "exo_controllers", "exo_scoring"},
    "exo_tuner": {"exo_core", "exo_plant", "exo_controllers", "exo_scoring", "exo_sim"},
    "exo_bringup": {
        "exo_core",
        "exo_plant",
        "exo_controllers",
        "exo_bag",
        "exo_scoring",
        "exo_sim",
        "exo_tuner",
    },
}
# ROS-free: the cores (models, laws, metrics, engines, optimisers); the nodes are adapters.
ROS = (
    "rclpy",
    "sensor_msgs",
    "geometry_msgs",
    "rosgraph_msgs",
    "diagnostic_msgs",
    "std_msgs",
    "visualization_msgs",
)
PURE = ("exo_core", "exo_plant", "exo_controllers", "exo_scoring", "exo_sim", "exo_tuner")
ADAPTERS = ("nodes", "ros")


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module.split(".")[0])
    return out


def _modules(package: str) -> list[Path]:
    return sorted((SRC / package / package).rglob("*.py"))


@pytest.mark.parametrize("package", sorted(ALLOWED))
def test_no_import_runs_up(package: str) -> None:
    assert _modules(package), package
    for path in _modules(package):
        ours = {m for m in _imports(path) if m.startswith("exo_")} - {package}
        assert ours <= ALLOWED[package], (
            f"{path.relative_to(SRC)} imports {ours - ALLOWED[package]}"
        )


@pytest.mark.parametrize("package", PURE)
def test_the_cores_import_no_ros(package: str) -> None:
    for path in _modules(package):
        if set(path.relative_to(SRC / package / package).parts[:-1]) & set(ADAPTERS):
            continue
        ros = _imports(path) & set(ROS)
        assert not ros, f"{path.relative_to(SRC)} imports {ros}"


@pytest.mark.parametrize("package", sorted(ALLOWED))
def test_package_xml_declares_what_the_code_imports(package: str) -> None:
    root = ET.parse(SRC / package / "package.xml").getroot()
    declared = {e.text for e in root.iter("exec_depend")}
    used = set().union(*(_imports(p) for p in _modules(package)))
    ours = {m for m in used if m.startswith("exo_")} - {package}
    assert ours <= declared, f"{package}/package.xml lacks {ours - declared}"
    for msgs in set(ROS) & used:
        assert msgs in declared, f"{package}/package.xml lacks {msgs}"
