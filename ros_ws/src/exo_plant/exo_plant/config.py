"""The plant side of a scenario: a frozen, validated configuration built once and passed down."""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass

from exo_core.config import (
    MAX_PHASES,
    MAX_STEPS,
    MAX_SUBSTEPS,
    RATE_RANGE,
    bounded,
    check_rate,
    config_from_mapping,
    shown,
)
from exo_core.errors import ParameterError
from exo_core.units import NS_PER_S
from exo_plant.gaits import REFERENCE_NAMES
from exo_plant.integrators import INTEGRATOR_MODELS, INTEGRATORS
from exo_plant.registry import check_model

MAX_STD_RAD = 1.0
"""Largest std of the seeded initial offset and sensor noise, rad: a noise study goes to a few
hundredths; at 1 rad (57 deg) a measured angle no longer says where the joint is."""


MAX_SKELETON_PERIOD_S = 1e6
"""Longest ``skeleton_period_s``, s (11.6 days of sim time): a run shorter than the period gets
one skeleton, at t = 0."""


def check_steps(key: str, duration_s: float, control_period_s: float) -> int:
    """The control steps in ``duration_s``; a run past ``MAX_STEPS`` is refused under ``key``."""
    steps = duration_s / control_period_s
    if not steps <= MAX_STEPS:
        raise ParameterError(
            key,
            duration_s,
            f"{steps:.3g} control periods of {control_period_s:g} s; at most {MAX_STEPS} "
            f"({MAX_STEPS * control_period_s:g} s at this period)",
        )
    return max(1, round(steps))


_NODE_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")  # rcl's rule for a node's base name
MAX_NODE_NAME = 255  # rmw's longest node name


def check_node_name(key: str, name: str) -> None:
    """``name`` must be empty or a node's base name (what a controller signs its answers with).

    A state is addressed to the node name in ``header.frame_id`` and the answer must carry the
    same: ``/pd`` or ``ns/pd`` would match no controller, and every step would wait in vain.
    """
    if name and not (len(name) <= MAX_NODE_NAME and _NODE_NAME.fullmatch(name)):
        base = name.rsplit("/", 1)[-1]
        fits = base != name and len(base) <= MAX_NODE_NAME and _NODE_NAME.fullmatch(base)
        hint = f" (did you mean {base!r}?)" if fits else ""
        raise ParameterError(
            key,
            shown(name),
            f"must be a node's name: at most {MAX_NODE_NAME} letters, digits and '_', "
            f"no namespace{hint}",
        )


@dataclass(frozen=True)
class PlantConfig:
    """Everything the plant needs; defaults are the demo scenario.

    Attributes:
        model: model name (``exo_plant.registry.model_names``).
        control_period_s: control period, s; must be a whole number of nanoseconds.
        substeps: integrator steps per control period; 0 = the model's default for its
            integrator (RK4: 1, and 5 for walker9's stiff contact; rosenbrock: 4).
        integrator: ``rk4`` (the reference) or ``rosenbrock`` (walker9 only: the compiled
            two-stage Rosenbrock-W step of ``exo_plant.models.walker9_kernel``, within the
            tolerances its tests state of a converged RK4); empty = the model's default
            (walker9: ``rosenbrock``, every other model ``rk4``).
        duration_s: simulated time, s; 0 means the reference's whole duration. At most
            ``MAX_STEPS`` (5 000 000) control periods.
        phases: consecutive single support phases in the reference.
        seed: seed of every random draw of the plant (initial offset, sensor noise).
        initial_offset_std_rad: std of the seeded initial position offset from the reference, rad,
            within [0, 1].
        sensor_noise_std_rad: std of the seeded joint-angle measurement noise, rad, within
            [0, 1].
        effort_limit_n_m: symmetric saturation of the applied effort, N m (inf: none).
        friction: joint friction where the model defines it (``leg7``: eqs 44-46 with the
            paper's parameters); the controllers' model copies never include it.
        reference_amplitudes_deg, reference_period_s: the reference's shape where the model's
            reference takes one (``leg7``: per-joint amplitudes, deg, inside the joint limits);
            empty / 0 = the default.
        subject_height_m, subject_mass_kg: a subject of one's own for ``leg7`` (Contini's
            equations); 0 = the paper's Table 4 subject (73.95 kg, 1.70 m).
        capacitor_initial_v: ``prosthesis3``'s ultracapacitor voltage at t = 0, V; 0 = Table
            I's 20 V. Below the drive's backup threshold (0.5 V) the knee starts in backup mode.
        gait: the model's reference by name, where it has a choice (``exo_plant.gaits``).
            walker9: ``project`` (this project's collocation) or ``original`` (the original
            model's), at the collocation's stored states; with ``_spline``
            (``project_spline``), the rates from the slope of a spline through the positions
            instead (``exo_plant.references.walker9``); empty = ``project``. leg7:
            ``out_and_back`` (the raised cosines; empty means it) or ``paper_load`` (the
            periodic movement with Table 5's peak torques, ``exo_plant.references.leg7``).
    """

    model: str = "ssp4"
    control_period_s: float = bounded(0.001, low=0.0)
    substeps: int = bounded(0, low=0, high=MAX_SUBSTEPS)
    duration_s: float = bounded(0.0, low=0.0)
    phases: int = bounded(1, low=1, high=MAX_PHASES)
    seed: int = bounded(0, low=0)
    initial_offset_std_rad: float = bounded(0.01, low=0.0, high=MAX_STD_RAD)
    sensor_noise_std_rad: float = bounded(0.0005, low=0.0, high=MAX_STD_RAD)
    effort_limit_n_m: float = bounded(500.0, low=0.0)
    friction: bool = True
    reference_amplitudes_deg: tuple[float, ...] = ()
    reference_period_s: float = bounded(0.0, low=0.0)
    subject_height_m: float = bounded(0.0, low=0.0)
    subject_mass_kg: float = bounded(0.0, low=0.0)
    capacitor_initial_v: float = bounded(0.0, low=0.0)
    gait: str = ""
    integrator: str = ""

    def __post_init__(self) -> None:
        check_model(self.model)
        if not (math.isfinite(self.control_period_s) and self.control_period_s > 0.0):
            raise ParameterError("control_period_s", self.control_period_s, "must be > 0")
        if abs(self.control_period_s * NS_PER_S - round(self.control_period_s * NS_PER_S)) > 1e-6:
            raise ParameterError(
                "control_period_s", self.control_period_s, "must be a whole number of ns"
            )
        if self.substeps < 0:
            raise ParameterError("substeps", self.substeps, "must be >= 1 (0: the model's default)")
        if not (math.isfinite(self.duration_s) and self.duration_s >= 0.0):
            raise ParameterError(
                "duration_s", self.duration_s, "must be finite and >= 0 (0: the whole reference)"
            )
        check_steps("duration_s", self.duration_s, self.control_period_s)
        if self.phases < 1:
            raise ParameterError("phases", self.phases, "must be >= 1")
        if self.seed < 0:
            raise ParameterError("seed", self.seed, "must be >= 0")
        for name in ("initial_offset_std_rad", "sensor_noise_std_rad"):
            value = getattr(self, name)
            if not 0.0 <= value <= MAX_STD_RAD:  # NaN is not
                raise ParameterError(name, value, f"must be within [0, {MAX_STD_RAD:g}] rad")
        if not (math.isfinite(self.capacitor_initial_v) and self.capacitor_initial_v >= 0.0):
            raise ParameterError(
                "capacitor_initial_v", self.capacitor_initial_v, "must be >= 0 (0: Table I's 20 V)"
            )
        if self.capacitor_initial_v and self.model != "prosthesis3":
            raise ParameterError(
                "capacitor_initial_v", self.capacitor_initial_v, "only prosthesis3 has a capacitor"
            )
        if not self.effort_limit_n_m > 0.0:
            raise ParameterError("effort_limit_n_m", self.effort_limit_n_m, "must be > 0")
        check_gait(self.gait, self.model)
        check_integrator(self.integrator, self.model)

    @property
    def control_period_ns(self) -> int:
        """Control period in integer nanoseconds: sim time is ``k * control_period_ns``."""
        return round(self.control_period_s * NS_PER_S)

    @classmethod
    def from_mapping(cls, values: Mapping[str, object]) -> PlantConfig:
        """Build from a mapping (YAML, ROS parameters), rejecting unknown keys by name."""
        return config_from_mapping(cls, values, "plant")


@dataclass(frozen=True)
class PlantNodeOptions:
    """The plant node's own parameters, beside the ``PlantConfig`` of the run.

    Attributes:
        command_timeout_s: wall-clock s; a step with no valid command by then gets zero effort.
        real_time_factor: 0 runs as fast as the controller answers; r in [0.001, 1000] paces
            the simulation at r times wall-clock speed (a factor set during a run paces it from
            that step on).
        wait_for_subscribers: ``/joint_states`` subscribers to wait for before step 0.
        wait_for_nodes: the nodes to wait for before step 0, each connected to the plant on
            every topic it has in common with it (``exo_plant.connection``); ``exo run`` and
            the launch file list the scenario's controller, perturbation and recorder.
        start_timeout_s: wall-clock s to wait for them (and ``wait_for_subscribers``); then the
            plant says what is missing and exits with status 4. 0: wait for ever.
        exit_when_done: shut down after the last step.
        autostart: start by itself once ``wait_for_subscribers`` are there (the in-process graph
            sets it false and starts the plant when every topic is matched).
        controller: the node name of the active controller, the only one whose answers are
            taken (others are counted as ``wrong_sender``) and, unless ``wait_for_subscribers``
            is 0, one of the nodes step 0 waits for; the plant node's default is the model's
            own (``ModelPolicy.controller``: lqr, periodic_lqr, impedance), as ``exo run`` and
            the launch file set the scenario's; "" asks any controller. Live: ``ros2 param
            set /plant controller NAME`` hands control to NAME at the next step if it runs and
            is active, else says why not.
        max_unanswered_share: the share of steps that may go without a valid command (zero
            effort: rejected, missing or late answers) before the run counts as failed: the
            plant says so and exits with status 3 (exo run too), in [0, 1]. When the addressed
            controller no longer answers (gone, deactivated) and its timeouts have failed the
            run whatever follows, the plant ends the run there instead of timing out at every
            remaining step.
        skeleton_period_s: sim s between two ``/skeleton`` messages (the model's skeleton as a
            ``visualization_msgs/MarkerArray``, ``exo_plant.skeleton``): one goes out with the
            first state at or after each multiple of it; 0 publishes none; at most
            ``MAX_SKELETON_PERIOD_S``. Default 0.02 (50 Hz).
    """

    command_timeout_s: float = bounded(2.0, low=0.0)
    real_time_factor: float = bounded(0.0, low=0.0, high=RATE_RANGE[1])
    wait_for_subscribers: int = bounded(1, low=0)
    wait_for_nodes: tuple[str, ...] = ()
    start_timeout_s: float = bounded(60.0, low=0.0)
    exit_when_done: bool = True
    autostart: bool = True
    controller: str = ""
    max_unanswered_share: float = bounded(0.1, low=0.0, high=1.0)
    skeleton_period_s: float = bounded(0.02, low=0.0, high=MAX_SKELETON_PERIOD_S)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.command_timeout_s) and self.command_timeout_s > 0.0):
            raise ParameterError("command_timeout_s", self.command_timeout_s, "must be > 0")
        check_rate("real_time_factor", self.real_time_factor)
        if self.wait_for_subscribers < 0:
            raise ParameterError("wait_for_subscribers", self.wait_for_subscribers, "must be >= 0")
        check_node_name("controller", self.controller)
        for name in self.wait_for_nodes:
            if not name:
                raise ParameterError(
                    "wait_for_nodes", list(self.wait_for_nodes), "has an empty name"
                )
            check_node_name("wait_for_nodes", name)
        if not 0.0 <= self.start_timeout_s < math.inf:  # NaN fails too
            raise ParameterError(
                "start_timeout_s", self.start_timeout_s, "must be >= 0 and finite (0: no limit)"
            )
        if not 0.0 <= self.max_unanswered_share <= 1.0:  # NaN fails too
            raise ParameterError(
                "max_unanswered_share", self.max_unanswered_share, "must be within [0, 1]"
            )
        if not 0.0 <= self.skeleton_period_s <= MAX_SKELETON_PERIOD_S:  # NaN fails too
            raise ParameterError(
                "skeleton_period_s",
                self.skeleton_period_s,
                f"must be within [0, {MAX_SKELETON_PERIOD_S:g}] s (0: no skeleton)",
            )

    @property
    def skeleton_period_ns(self) -> int:
        """``skeleton_period_s`` in ns (at least 1 when it is not 0)."""
        if self.skeleton_period_s == 0.0:
            return 0
        return max(1, round(self.skeleton_period_s * NS_PER_S))

    @classmethod
    def from_mapping(cls, values: Mapping[str, object]) -> PlantNodeOptions:
        """Build from a mapping, rejecting unknown keys by name."""
        return config_from_mapping(cls, values, "plant node")


def check_integrator(integrator: str, model: str) -> None:
    """An integrator must be one of ``INTEGRATORS`` (or empty: RK4) and written for the model."""
    if integrator and integrator not in INTEGRATORS:
        raise ParameterError(
            "integrator", integrator, f"must be one of {', '.join(INTEGRATORS)} (or empty)"
        )
    models = INTEGRATOR_MODELS.get(integrator)
    if models is not None and model not in models:
        raise ParameterError(
            "integrator", integrator, f"is written for {', '.join(models)} only, not {model}"
        )


def check_gait(gait: str, model: str) -> None:
    """A named reference must be one of the model's (``REFERENCE_NAMES``), or empty."""
    names = REFERENCE_NAMES.get(model)
    if gait and names is None:
        raise ParameterError(
            "gait", gait, f"only {' and '.join(REFERENCE_NAMES)} have a choice of reference"
        )
    if gait and names is not None and gait not in names:
        raise ParameterError(
            "gait", gait, f"must be one of {model}'s {', '.join(names)} (or empty)"
        )
