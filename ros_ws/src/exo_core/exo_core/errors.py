"""exostack's one error hierarchy: every error raised on purpose is an ``ExoError``.

Each carries a message a user can act on, so that an entry point (a node's ``main``, ``exo``)
turns any of them into one line and a non-zero status, never a traceback. The packages raise
these classes, or subclasses of their own (``exo_tuner.errors``), at their boundaries.
"""

from __future__ import annotations


class ExoError(Exception):
    """Base class of every error exostack raises on purpose.

    ``exit_status``: the status an entry point ends with for it (docs/tools.md, "Exit
    statuses"): 2, refused input, unless a subclass says otherwise.
    """

    exit_status = 2


class ParameterError(ExoError, ValueError):
    """A parameter broke a rule; the message names the parameter, its value and the rule."""

    def __init__(self, name: str, value: object, rule: str) -> None:
        self.name = name
        self.value = value
        self.rule = rule
        super().__init__(f"invalid parameter '{name}' = {value!r}: {rule}")

    def __reduce__(self) -> tuple[type, tuple[str, object, str]]:
        # Raised in a worker process (sweep, tuners), it must reach the parent whole.
        return (type(self), (self.name, self.value, self.rule))


class ScenarioError(ExoError):
    """A scenario file or its overrides cannot describe a run; the message says why."""


class CommandError(ExoError):
    """A joint command was rejected whole; ``reason`` is a short machine-readable word."""

    def __init__(self, reason: str, detail: str) -> None:
        self.reason = reason
        self.detail = detail
        super().__init__(f"{reason}: {detail}")

    def __reduce__(self) -> tuple[type, tuple[str, str]]:
        return (type(self), (self.reason, self.detail))


class DesignError(ExoError):
    """A controller's design failed numerically for its parameters.

    No stabilizing Riccati solution, a singular or non-finite linearization: the message names
    the law and the numerical cause.
    """


class EngineError(ExoError):
    """A simulation engine cannot run what it was given (a model or law it has no form of)."""


class GraphError(ExoError):
    """The in-process graph cannot run; the message says why.

    A node did not connect or answer in time, a process of it exited, or a controller node
    handed to it cannot join it.
    """


class BagError(ExoError):
    """A bag could not be written, read or interpreted; the message says which and why."""


class BagFileError(BagError):
    """The file system refused a bag's file: status 1, as any file that cannot be written.

    Cannot create, write or open it: a full disk, a missing folder, no permission. What is
    wrong with a bag's contents stays a ``BagError`` (refused input, status 2).
    """

    exit_status = 1


class ScoringError(ExoError, ValueError):
    """Run data handed to the scoring functions is inconsistent (shapes, lengths, emptiness).

    It is also a ``ValueError`` because it reports a bad argument value of a pure function.
    """
