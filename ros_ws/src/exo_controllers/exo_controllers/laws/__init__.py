"""Control laws: pure functions of (time, state) with no ROS."""

from exo_controllers.laws.base import ControlLaw, TrackingLaw, joint_gains
from exo_controllers.laws.ctc import (
    ComputedTorqueLaw,
    FeedbackLinearizedLaw,
    error_double_integrator,
    sampled_spectral_radius,
)
from exo_controllers.laws.fl_lqr import PAPER_Q_DIAG, PAPER_R_DIAG, FeedbackLinearizedLqr
from exo_controllers.laws.lqr import GainScheduledLqr, lqr_gain, validate_weights
from exo_controllers.laws.pd import PdLaw
from exo_controllers.laws.pid import PidLaw
from exo_controllers.laws.smc import SlidingModeLaw, sat

__all__ = [
    "PAPER_Q_DIAG",
    "PAPER_R_DIAG",
    "ComputedTorqueLaw",
    "ControlLaw",
    "FeedbackLinearizedLaw",
    "FeedbackLinearizedLqr",
    "GainScheduledLqr",
    "PdLaw",
    "PidLaw",
    "SlidingModeLaw",
    "TrackingLaw",
    "error_double_integrator",
    "joint_gains",
    "lqr_gain",
    "sampled_spectral_radius",
    "sat",
    "validate_weights",
]
