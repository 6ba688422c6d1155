"""walker9's states and joint torques as the scores index them, and the optimal gait they need.

``q = [hip_x, hip_y, trunk, hip_r, knee_r, ankle_r, hip_l, knee_l, ankle_l]`` (m, m, rad
absolute, rad relative; ``exo_plant.models.walker9``), ``x = [q, qd]``; the torques are the six
joints of ``q[3:]``, N m.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Final, Protocol

import numpy as np
from numpy.typing import ArrayLike

from exo_core.errors import ScoringError
from exo_core.units import FloatArray
from exo_plant.models.walker9 import JOINT_NAMES as WALKER9_JOINT_NAMES

if TYPE_CHECKING:
    from exo_plant.references.base import ReferenceSample

COORDINATE_NAMES: Final = WALKER9_JOINT_NAMES  # the model's coordinates, one definition
STATE_NAMES: Final = COORDINATE_NAMES + tuple(f"{name}_dot" for name in COORDINATE_NAMES)
TORQUE_NAMES: Final = COORDINATE_NAMES[3:]
NQ: Final = 9
N_STATES: Final = 18
N_JOINTS: Final = 6
HIP_Y: Final = 1  # index of the hip height in q


class OptimalGait(Protocol):
    """What the scores need of the optimal gait (``Walker9Reference`` offers it)."""

    @property
    def phase_duration_s(self) -> float:
        """One gait cycle, s."""
        ...

    def sample_many(self, t_s: FloatArray) -> ReferenceSample:
        """``x_o`` at many times: ``q`` and ``qd`` rows."""
        ...

    def feedforward_many(self, t_s: FloatArray) -> FloatArray:
        """``u_o`` at many times: rows of six joint torques, N m."""
        ...


def packaged_gait(t_end_s: float = 0.0) -> OptimalGait:
    """The packaged optimal gait, with enough cycles to cover ``[0, t_end_s]``."""
    from exo_plant.references.walker9 import HALF_CYCLE_S, Walker9Reference

    cycles = max(1, math.ceil(t_end_s / (2.0 * HALF_CYCLE_S) - 1e-9))
    return Walker9Reference(cycles)


def checked_array(name: str, values: ArrayLike, shape: tuple[int | None, ...]) -> FloatArray:
    """``values`` as a float array of ``shape`` (``None``: any length), or ``ScoringError``."""
    out = np.asarray(values, dtype=np.float64)
    if out.ndim != len(shape) or any(
        want is not None and have != want for have, want in zip(out.shape, shape, strict=True)
    ):
        expected = tuple("n" if want is None else want for want in shape)
        raise ScoringError(f"{name} has shape {out.shape}, expected {expected}")
    return out
