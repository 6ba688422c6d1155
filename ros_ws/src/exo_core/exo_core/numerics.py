"""The same numbers on every x86-64 machine: NumPy's AVX-512 kernels left out of the choice.

NumPy picks, when it is imported, the fastest kernel its build has for the CPU it runs on. For
float64 ``exp``, ``log``, ``power`` (``**``), ``expm1``, ``log1p``, ``arctan2``, ``tan``, the
inverse and hyperbolic functions but ``tanh``, and ``cbrt``, the kernels for AVX-512 (NumPy's
``X86_V4`` and ``AVX512_ICL`` targets) give other last bits than the ones for AVX2 (``X86_V3``),
which for these functions are the C library's. A machine with AVX-512 then computed another
prosthesis3 reference (its hip height is a soft maximum, ``np.exp`` and ``np.log``) and another
spline decoding (``10.0 ** v``), and a search as chaotic as NSBBO's went elsewhere from the
first generations: at the paper's spline budget, seed 1, an AVX-512 machine found a front of 49
points with 1 eligible where an AVX2 one finds the documented 50 with 4 (docs/results,
2026-12-24); with those kernels left out, the AVX-512 machine finds the documented front, its
chosen point the ``low`` preset, to the bit.

``NPY_DISABLE_CPU_FEATURES`` is NumPy's own switch for this, read once when NumPy is imported:
``pin_numpy_dispatch`` sets it (unless the user has) before anything imports NumPy, in every
process exostack starts: the ``exo`` command (``exo_bringup.cli``), the executables
(``exo_core.launcher``), the test session (``tests/conftest.py``) and, through the environment,
every process those start (workers, the bag writer). A script of one's own that imports exostack
calls it first, or sets the variable itself. The AVX2 kernels stay: their ``tanh`` is not the C
library's either, but it is the same on AVX2 and AVX-512 machines. What is left to differ
between machines is outside NumPy's dispatch: OpenBLAS picks its kernels too (pinned here by
``OPENBLAS_CORETYPE`` where the machine sets it), and numba compiles for the CPU at hand (its
code calls the C library's functions, whose results do not depend on it).
"""

from __future__ import annotations

import os
import sys
from typing import Final

NUMPY_DISABLED_FEATURES: Final = "X86_V4 AVX512_ICL AVX512_SPR"
"""NumPy's dispatch targets beyond AVX2 (``numpy._core._multiarray_umath.__cpu_dispatch__``);
a CPU without them is not affected, and a name NumPy does not know is ignored."""
VARIABLE: Final = "NPY_DISABLE_CPU_FEATURES"


def pin_numpy_dispatch() -> bool:
    """Set ``NPY_DISABLE_CPU_FEATURES`` for this process and its children, unless it is set.

    Returns whether it is in force for this process: False when NumPy was imported before
    (NumPy reads the variable once; the children still get it).
    """
    os.environ.setdefault(VARIABLE, NUMPY_DISABLED_FEATURES)
    return "numpy" not in sys.modules
