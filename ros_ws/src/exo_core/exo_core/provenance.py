"""What a recorded run says about itself: scenario, model, controller, seed, versions."""

from __future__ import annotations

import json
import platform
from dataclasses import asdict
from importlib import metadata
from typing import Any

_DISTRIBUTIONS = (
    "exo_core",
    "exo_plant",
    "exo_controllers",
    "exo_bag",
    "exo_scoring",
    "exo_sim",
    "exo_tuner",
    "exo_bringup",
    "pin",
    "numpy",
    "scipy",
    "mcap",
    "ros-rclpy",
)


def versions() -> dict[str, str]:
    """Installed versions of the packages that shape a run's numbers."""
    out = {"python": platform.python_version()}
    for name in _DISTRIBUTIONS:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def run_metadata(plant: Any, controller: Any) -> dict[str, str]:
    """The bag's ``exostack`` metadata record (string values, JSON where structured).

    ``plant`` and ``controller`` are the run's config dataclasses (``PlantConfig``,
    ``ControllerConfig``): their ``model``, ``controller`` and ``seed`` fields are read.
    """
    return {
        "scenario": json.dumps(
            {"plant": asdict(plant), "controller": asdict(controller)}, sort_keys=True
        ),
        "model": plant.model,
        "controller": controller.controller,
        "seed": str(plant.seed),
        "versions": json.dumps(versions(), sort_keys=True),
    }
