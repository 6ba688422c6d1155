"""Console scripts that stop in one line when SIGINT or SIGTERM comes while they import.

A node's module imports rclpy, NumPy, SciPy and Pinocchio before its ``main`` can install a
signal handler: a second or more on a loaded machine. Ctrl-C in that time printed Python's
``KeyboardInterrupt`` traceback from inside an import, and SIGTERM ended the process without a
word (found by a new user's trial). So every executable's entry point is ``start(...)`` of this
module, which imports nothing but the standard library: it installs handlers first, imports the
node's module, and hands over to its ``main`` (which installs its own, ``exo_core.ros.entry``).
A signal before that ends the process with ``LABEL: SIGINT while starting; stopped`` and status
128 + the signal's number.
"""

from __future__ import annotations

import importlib
import signal
import sys
from collections.abc import Callable
from types import FrameType

from exo_core.numerics import pin_numpy_dispatch


class _Stopped(BaseException):
    """A signal that came while the executable was importing."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def _stop(signum: int, frame: FrameType | None) -> None:
    del frame
    raise _Stopped(signum)


def start(label: str, target: str, *args: object) -> None:
    """Import ``target`` (``module:function``) under the handlers above, then call it.

    ``args`` are passed to the function (the law's name for a controller executable). NumPy's
    kernels are pinned first (``exo_core.numerics``): the node's module imports NumPy.
    """
    pin_numpy_dispatch()
    previous = {sig: signal.signal(sig, _stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    module, _, name = target.partition(":")
    try:
        function: Callable[..., None] = getattr(importlib.import_module(module), name)
    except _Stopped as stop:
        print(
            f"{label}: {signal.Signals(stop.signum).name} while starting; stopped", file=sys.stderr
        )
        raise SystemExit(128 + stop.signum) from None
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    function(*args)


def executable(label: str, target: str, *args: object) -> Callable[[], None]:
    """An entry point (``console_scripts``) that runs ``start(label, target, *args)``."""
    return lambda: start(label, target, *args)
