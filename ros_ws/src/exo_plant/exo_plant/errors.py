"""Errors raised by exo_plant, each with a message a user can act on."""

from __future__ import annotations


class ExoPlantError(Exception):
    """Base class of every error exo_plant raises on purpose."""


class ParameterError(ExoPlantError, ValueError):
    """A parameter broke a rule; the message names the parameter, its value and the rule."""

    def __init__(self, name: str, value: object, rule: str) -> None:
        self.name = name
        self.value = value
        self.rule = rule
        super().__init__(f"invalid parameter '{name}' = {value!r}: {rule}")


class CommandError(ExoPlantError):
    """A joint command was rejected whole; ``reason`` is a short machine-readable word."""

    def __init__(self, reason: str, detail: str) -> None:
        self.reason = reason
        super().__init__(f"{reason}: {detail}")
