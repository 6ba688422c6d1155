"""NumPy's AVX-512 kernels are left out in every process exostack starts (exo_core.numerics)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from exo_core.numerics import NUMPY_DISABLED_FEATURES, VARIABLE, pin_numpy_dispatch

PROBE = (
    "from exo_core.numerics import pin_numpy_dispatch; "
    "print(pin_numpy_dispatch()); import numpy as np; "
    "from numpy._core._multiarray_umath import __cpu_features__ as f; "
    "print(f.get('X86_V4'), f.get('AVX512_ICL'))"
)


def _probe(env: dict[str, str]) -> list[str]:
    out = subprocess.run(
        [sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, check=True
    )
    return out.stdout.split("\n")


def test_a_process_that_pins_first_runs_no_avx512_kernel() -> None:
    env = {k: v for k, v in os.environ.items() if k != VARIABLE}
    lines = _probe(env)
    assert lines[0] == "True"  # in force: NumPy not imported yet
    assert lines[1] == "False False"  # neither target in use, whatever the CPU has


def test_the_users_own_setting_is_kept() -> None:
    env = {**os.environ, VARIABLE: "AVX512_SPR"}
    script = (
        "import os; from exo_core.numerics import pin_numpy_dispatch; pin_numpy_dispatch(); "
        f"print(os.environ[{VARIABLE!r}])"
    )
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True)
    assert out.stdout.strip() == "AVX512_SPR"


def test_too_late_once_numpy_is_imported() -> None:
    import numpy  # noqa: F401  (this process has it: the pin comes too late here)

    assert pin_numpy_dispatch() is False
    assert os.environ[VARIABLE]  # the children get it all the same


def test_the_makefile_exports_the_same_features() -> None:
    makefile = Path(__file__).resolve().parents[4] / "Makefile"
    if not makefile.is_file():
        pytest.skip("not run from the repository (no Makefile beside ros_ws)")
    found = re.search(r"^export NPY_DISABLE_CPU_FEATURES \?= (.+)$", makefile.read_text(), re.M)
    assert found is not None and found.group(1).strip() == NUMPY_DISABLED_FEATURES
