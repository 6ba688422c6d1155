"""A signal while an executable imports its node ends it in one line (``exo_core.launcher``).

The node module here signals its own process in the middle of its import, as Ctrl-C does when
it comes while rclpy, SciPy and Pinocchio load: one line, status 128 + the signal, no traceback.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

SLOW_NODE = """
import os, signal, time
os.kill(os.getpid(), signal.{name})
time.sleep(30)  # the rest of a long import; the signal ends it first

def main():
    print("main ran")
"""


def _run(tmp_path: Path, source: str) -> subprocess.CompletedProcess[str]:
    (tmp_path / "slow_node.py").write_text(source)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), *sys.path])}
    code = "from exo_core.launcher import start; start('slow', 'slow_node:main')"
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120
    )


@pytest.mark.parametrize("name", ["SIGINT", "SIGTERM"])
def test_a_signal_during_the_import_is_one_line(tmp_path: Path, name: str) -> None:
    done = _run(tmp_path, SLOW_NODE.format(name=name))
    assert done.returncode == 128 + getattr(signal, name)
    assert done.stderr == f"slow: {name} while starting; stopped\n"
    assert "main ran" not in done.stdout


def test_without_a_signal_main_runs(tmp_path: Path) -> None:
    done = _run(tmp_path, "def main():\n    print('main ran')\n")
    assert done.returncode == 0 and done.stdout == "main ran\n"
