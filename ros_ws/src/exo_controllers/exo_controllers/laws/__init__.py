"""Control laws: pure functions of (time, state) with no ROS."""

from exo_controllers.laws.base import ControlLaw, TrackingLaw
from exo_controllers.laws.lqr import GainScheduledLqr, lqr_gain, validate_weights
from exo_controllers.laws.pd import PdLaw

__all__ = ["ControlLaw", "GainScheduledLqr", "PdLaw", "TrackingLaw", "lqr_gain", "validate_weights"]
