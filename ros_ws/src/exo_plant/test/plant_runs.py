"""A plant run compiled and as the reference, for the compiled kernels' conformance tests."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from exo_plant.config import PlantConfig
from exo_plant.plant_core import PlantCore


def compiled_and_reference(
    config: PlantConfig,
    kp: float | np.ndarray,
    kd: float | np.ndarray,
    record: Callable[[PlantCore], np.ndarray],
) -> tuple[np.ndarray, np.ndarray]:
    """``record(core)`` after every step of ``config`` compiled, then with ``compiled=False``.

    Both under the same tracking law, ``u = u0 - kp (q - q0) - kd (qd - qd0)`` on the plant's
    own ``/reference``; each plant is checked to step the way it was asked to.
    """
    runs = []
    for compiled in (True, False):
        core = PlantCore(config, compiled=compiled)
        assert core.compiled is compiled
        rows = []
        while not core.done:
            q0, qd0, u0 = core.reference_at(core.t_ns)
            m = core.measure()
            core.advance(u0 - kp * (m.q_measured - q0) - kd * (m.qd - qd0))
            rows.append(record(core))
        runs.append(np.array(rows))
    return runs[0], runs[1]
