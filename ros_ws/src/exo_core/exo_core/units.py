"""Units and array types every package shares."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

NS_PER_S = 1_000_000_000  # ns per s: sim time is an integer count of nanoseconds
FloatArray = NDArray[np.float64]
