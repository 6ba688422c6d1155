"""Test-wide setup: DDS discovery stays on this machine, in a domain of this test run's own;
NumPy's kernels are those of every exostack process; SIGINT is taken as Python takes it by
default, however the run was started."""

from __future__ import annotations

import os
import signal

from exo_core.numerics import VARIABLE, pin_numpy_dispatch

# NumPy's kernels as every exostack process has them (exo_core.numerics), before any import of
# NumPy: the tests compare runs in this process with runs of the exo command and executables.
# (Set in the environment from the start, as the Makefile does, NumPy read it whenever it came.)
_GIVEN = VARIABLE in os.environ
assert pin_numpy_dispatch() or _GIVEN, "NumPy was imported before tests/conftest.py"
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))

# A non-interactive shell starts its background jobs with SIGINT ignored (POSIX), every child
# inherits that, and exostack keeps a signal it was started ignoring, as Python does
# (``SignalStop``). The tests that send SIGINT to a run (``test_run_signals.py``) then saw it
# run to its end: a fresh clone's ``make test`` started as ``(cmd &)`` failed two of them
# (2026-12-24). Python's own handler here; a child this session starts takes SIGINT by default.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
