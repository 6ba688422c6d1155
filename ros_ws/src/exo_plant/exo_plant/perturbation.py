"""Fore-aft hip-force perturbations (Nataraj & van den Bogert 2017), as a seeded schedule.

The paper's two random perturbations are piecewise constant over ``interval_s = 0.1`` s:

* ``type1``: magnitude uniform in ``[0, B(t)]`` with the bound ``B(t) = growth * t`` growing at
  10 N/s (evaluated at each interval's start), always forward (+x): it ends every walk
  eventually, which gives the time-to-fall.
* ``type2``: uniform in ``[-5, 5]`` N: small bidirectional pushes a controller should survive.

For quick experiments there are also ``step`` (a constant force from ``t0`` on) and ``impulse``
(a force held for ``impulse_duration_s`` from ``t0``). The whole schedule is a pure function of
the configuration and the seed: a list of ``(stamp_ns, force_x_n)`` at each interval's start,
which the plant holds from its stamp (zero-order hold). The perturbation node publishes every
entry ahead of its start, so the plant applies the same sequence whatever the message timing,
and the headless loop applies the same list directly.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from exo_core.config import bounded, config_from_mapping
from exo_core.errors import ParameterError
from exo_core.units import NS_PER_S
from exo_plant.perturbation_kinds import KINDS


@dataclass(frozen=True)
class PerturbationConfig:
    """One perturbation; defaults are the paper's.

    Attributes:
        kind: ``none``, ``type1``, ``type2``, ``step`` or ``impulse``.
        seed: seed of the random magnitudes (its own stream, apart from the plant's).
        interval_s: length of each constant piece, s.
        growth_n_per_s: type 1's bound growth, N/s.
        type2_max_n: type 2's magnitude bound, N.
        force_n: the step's or impulse's force, N (+ forward).
        start_s: when the step or impulse begins, s.
        impulse_duration_s: how long the impulse lasts, s.
    """

    kind: str = "none"
    seed: int = bounded(0, low=0)
    interval_s: float = bounded(0.1, low=0.0)
    growth_n_per_s: float = bounded(10.0, low=0.0)
    type2_max_n: float = bounded(5.0, low=0.0)
    force_n: float = 50.0
    start_s: float = bounded(0.1, low=0.0)
    impulse_duration_s: float = bounded(0.05, low=0.0)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ParameterError("perturbation", self.kind, f"must be one of {', '.join(KINDS)}")
        for name in ("interval_s", "impulse_duration_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ParameterError(name, value, "must be > 0")
        for name in ("growth_n_per_s", "type2_max_n", "start_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(name, value, "must be finite and >= 0")
        if not math.isfinite(self.force_n):
            raise ParameterError("force_n", self.force_n, "must be finite")
        if self.seed < 0:
            raise ParameterError("seed", self.seed, "must be >= 0")

    @classmethod
    def from_mapping(cls, values: Mapping[str, object]) -> PerturbationConfig:
        """Build from a mapping (YAML, ROS parameters), rejecting unknown keys by name."""
        return config_from_mapping(cls, values, "perturbation")


@dataclass(frozen=True)
class PerturbationNodeOptions:
    """The perturbation node's own parameters, beside its ``PerturbationConfig``.

    Attributes:
        duration_s: how much schedule to make, s; 0 (the default): as far as ``/clock`` goes.
            The schedule of a longer span begins with that of a shorter one, so a run's forces
            do not depend on it.
        lead_s: how far ahead of its stamp each force goes out, s.
        wait_for_subscribers: ``/hip_force`` subscriptions its publisher must have matched
            before the first force goes out (the plant; and the recorder, when one records:
            ``exo run`` and the launch file set 2 then); the forces wait, in order
            (``exo_core.ros.held``: DDS discovery is asymmetric).
    """

    duration_s: float = bounded(0.0, low=0.0)
    lead_s: float = bounded(0.5, low=0.0)
    wait_for_subscribers: int = bounded(1, low=0)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.duration_s) and self.duration_s >= 0.0):
            raise ParameterError("duration_s", self.duration_s, "must be >= 0 (0: follow /clock)")
        if not (math.isfinite(self.lead_s) and self.lead_s > 0.0):
            raise ParameterError("lead_s", self.lead_s, "must be > 0")
        if self.wait_for_subscribers < 0:
            raise ParameterError("wait_for_subscribers", self.wait_for_subscribers, "must be >= 0")

    @classmethod
    def from_mapping(cls, values: Mapping[str, object]) -> PerturbationNodeOptions:
        """Build from a mapping, rejecting unknown keys by name."""
        return config_from_mapping(cls, values, "perturbation node")


def schedule(config: PerturbationConfig, duration_s: float) -> list[tuple[int, float]]:
    """Every force change over ``[0, duration_s]`` as ``(stamp_ns, force_x_n)``, in time order."""
    if config.kind == "none":
        return []
    if config.kind == "step":
        return [(round(config.start_s * NS_PER_S), config.force_n)]
    if config.kind == "impulse":
        start = round(config.start_s * NS_PER_S)
        end = round((config.start_s + config.impulse_duration_s) * NS_PER_S)
        return [(start, config.force_n), (end, 0.0)]
    n = max(1, math.ceil(duration_s / config.interval_s))
    starts_s = np.arange(n) * config.interval_s
    rng = np.random.default_rng(np.random.SeedSequence([config.seed, 0x9E27]))
    draws = rng.uniform(0.0, 1.0, n)
    if config.kind == "type1":
        forces = draws * config.growth_n_per_s * starts_s  # uniform in [0, B(t)], forward
    else:
        forces = (2.0 * draws - 1.0) * config.type2_max_n  # uniform in [-max, max]
    return [(round(t * NS_PER_S), float(f)) for t, f in zip(starts_s, forces, strict=True)]
