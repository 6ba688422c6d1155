"""Each model's own way of being run: the defaults a scenario of that model starts from.

A value of a run comes from, lowest first: the config dataclass's default, the model's policy
here, a scenario file, and flags (for a node: ROS's ``--params-file`` and ``-p`` overrides, which
win over the declared default). The policy is the model's, so every entry point applies the same
one: the scenario loader (``exo_bringup.scenario``), the plant node and the controller nodes
declare their parameters with these defaults once ``model`` and ``duration_s`` are known.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from exo_plant.config import PlantConfig
from exo_plant.references.walker9 import CYCLE_S as WALKER9_CYCLE_S

_PLANT = PlantConfig()


@dataclass(frozen=True)
class ModelPolicy:
    """How a model runs unless the scenario says otherwise.

    Attributes:
        controller: the controller a scenario of this model gets when it names none.
        control_period_s: control period, s.
        initial_offset_std_rad, sensor_noise_std_rad: the plant's seeded initial offset and
            joint-angle noise, rad.
        cycle_s: > 0 for a reference that is one periodic cycle repeated: without ``phases``,
            a run of ``duration_s`` takes the cycles that cover it (else the reference would
            hold its last state).
    """

    controller: str
    control_period_s: float = _PLANT.control_period_s
    initial_offset_std_rad: float = _PLANT.initial_offset_std_rad
    sensor_noise_std_rad: float = _PLANT.sensor_noise_std_rad
    cycle_s: float = 0.0

    def phases(self, duration_s: float) -> int:
        """Reference phases of a run of ``duration_s`` (0: the whole reference)."""
        if self.cycle_s > 0.0 and duration_s > 0.0:
            return max(1, math.ceil(duration_s / self.cycle_s - 1e-9))
        return _PLANT.phases

    def plant_defaults(self, duration_s: float) -> dict[str, object]:
        """The ``PlantConfig`` defaults of this model for a run of ``duration_s``."""
        return {
            "control_period_s": self.control_period_s,
            "initial_offset_std_rad": self.initial_offset_std_rad,
            "sensor_noise_std_rad": self.sensor_noise_std_rad,
            "phases": self.phases(duration_s),
        }

    def plant_node_defaults(self) -> dict[str, object]:
        """The ``PlantNodeOptions`` defaults of this model: the controller the plant asks.

        A plant answers only commands signed by the controller it asks (``controller``);
        started by hand from a scenario file, that is the model's own, as ``exo run`` and the
        launch file ask the scenario's (``exo_bringup.scenario._controller_name``).
        """
        return {"controller": self.controller}

    def controller_defaults(self, duration_s: float) -> dict[str, object]:
        """The controller's defaults that must equal the plant's (its tables' grid and span)."""
        return {"control_period_s": self.control_period_s, "phases": self.phases(duration_s)}


MODEL_POLICIES: Mapping[str, ModelPolicy] = MappingProxyType(
    {
        "ssp4": ModelPolicy("lqr"),
        "leg7": ModelPolicy("lqr"),
        # Nataraj 2017: the periodic LQR on the optimal gait, repeated over the run.
        "walker9": ModelPolicy("periodic_lqr", cycle_s=WALKER9_CYCLE_S),
        # Khademi 2018 simulated a continuous-time controller: 20 kHz reproduces it, since Table
        # V's knee gains need K_IC dt / M33 <= 0.5 (exo_controllers.laws.impedance
        # SAMPLED_LOOP_LIMIT). Exact sensors, starting on the reference: Table V's stiff knee
        # turns 0.5 mrad of angle noise into kN m of knee torque.
        "prosthesis3": ModelPolicy(
            "impedance", control_period_s=5e-5, initial_offset_std_rad=0.0, sensor_noise_std_rad=0.0
        ),
    }
)


def model_policy(model: str) -> ModelPolicy:
    """The policy of ``model`` (its ``ModelSpec``), refusing an unknown model by name."""
    from exo_plant.registry import model_spec

    return model_spec(model).policy
