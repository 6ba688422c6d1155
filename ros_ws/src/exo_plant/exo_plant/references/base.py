"""What a reference trajectory offers: smooth ``q(t)`` with its first two derivatives."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from exo_plant.models.base import FloatArray


@dataclass(frozen=True)
class ReferenceSample:
    """Desired position (rad), velocity (rad/s) and acceleration (rad/s^2) at one time."""

    q: FloatArray
    qd: FloatArray
    qdd: FloatArray


class Reference(Protocol):
    """A reference in a model's generalized coordinates, defined on ``[0, duration_s]``."""

    @property
    def duration_s(self) -> float:
        """Length of the reference, s."""
        ...

    @property
    def phase_duration_s(self) -> float:
        """Length of one phase, s; phases repeat and the plant re-seats its state between them."""
        ...

    def sample(self, t_s: float) -> ReferenceSample:
        """The reference at ``t_s`` (clamped into the reference's span)."""
        ...

    def sample_many(self, t_s: FloatArray) -> ReferenceSample:
        """The reference at many times at once: arrays of shape ``(len(t_s), n)``."""
        ...

    def phase_jump(self) -> tuple[FloatArray, FloatArray]:
        """Start of a phase minus the end of the one before: ``(dq, dqd)``."""
        ...
