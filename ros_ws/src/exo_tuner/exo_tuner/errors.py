"""Errors raised by exo_tuner.

Every failure that exo_tuner reports to its callers is an ``ExoTunerError``, so that the command
line and the nodes can turn them into one-line messages instead of tracebacks.
"""


class ExoTunerError(Exception):
    """Base class of all errors exo_tuner raises on purpose."""


class BagError(ExoTunerError):
    """A bag could not be written, read or interpreted; the message says which and why."""


class ScoringError(ExoTunerError, ValueError):
    """Run data handed to the scoring functions is inconsistent (shapes, lengths, emptiness).

    It is also a ``ValueError`` because it reports a bad argument value of a pure function.
    """


class ParameterError(ExoTunerError):
    """A node parameter has a value the node cannot use; the message names the parameter."""
