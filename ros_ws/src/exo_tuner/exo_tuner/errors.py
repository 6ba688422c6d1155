"""Errors raised by exo_tuner: the optimisers' and studies' part of ``exo_core.errors``."""

from __future__ import annotations

from exo_core.errors import ExoError


class ExoTunerError(ExoError):
    """Base class of the errors exo_tuner raises on purpose."""
