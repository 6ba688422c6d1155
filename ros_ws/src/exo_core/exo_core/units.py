"""Units and array types every package shares."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

NS_PER_S = 1_000_000_000  # ns per s: sim time is an integer count of nanoseconds
FloatArray = NDArray[np.float64]


def json_float(value: float) -> float | None:
    """``value`` for JSON: NaN and the infinities are not JSON numbers, so they are null."""
    value = float(value)
    return value if math.isfinite(value) else None
