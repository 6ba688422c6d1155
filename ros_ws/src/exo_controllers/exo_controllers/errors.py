"""Errors raised by exo_controllers."""

from __future__ import annotations

from exo_plant.errors import ParameterError

__all__ = ["ParameterError"]
