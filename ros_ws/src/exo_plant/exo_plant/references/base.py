"""What a reference trajectory offers: smooth ``q(t)`` with its first two derivatives."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from exo_core.units import FloatArray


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


class RepeatedMovement:
    """Shared parts of references that repeat one continuous movement ``n`` times.

    A subclass sets ``_period`` (s) and ``_n`` and implements ``sample_many``; the movement
    ends where the next starts, so there is no jump between phases.
    """

    _period: float
    _n: int
    _nq: int

    @property
    def duration_s(self) -> float:
        """All repetitions, s."""
        return self._period * self._n

    @property
    def phase_duration_s(self) -> float:
        """One movement, s."""
        return self._period

    def phase_jump(self) -> tuple[FloatArray, FloatArray]:
        """Continuous from one repetition to the next: no jump."""
        return np.zeros(self._nq), np.zeros(self._nq)

    def sample_many(self, t_s: FloatArray) -> ReferenceSample:
        """Rows of ``q, qd, qdd`` at every time."""
        raise NotImplementedError

    def sample(self, t_s: float) -> ReferenceSample:
        """The reference at ``t_s``."""
        s = self.sample_many(np.array([t_s]))
        return ReferenceSample(s.q[0], s.qd[0], s.qdd[0])
