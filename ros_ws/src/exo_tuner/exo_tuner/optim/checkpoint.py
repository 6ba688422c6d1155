"""Checkpoints of a pymoo search: the algorithm (with its population) and the global RNG states.

pymoo 0.6 draws from the algorithm's own generator, which the pickle carries; the global numpy
and Python states are saved too, for anything a problem might draw. The problem is left out
(it may hold closures or an executor) and re-attached by the caller on resume. The file is
replaced atomically, so a kill mid-write leaves the previous checkpoint.
"""

from __future__ import annotations

import pickle
import random
from collections.abc import Callable
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

Fail = Callable[[str, object, str], NoReturn]  # (parameter, value, rule): raises


def save_checkpoint(path: Path, algorithm: Any, settings: dict[str, object]) -> None:
    """Write ``algorithm`` and the RNG states to ``path``, tagged with ``settings``."""
    problem, algorithm.problem = algorithm.problem, None
    try:
        blob = pickle.dumps(
            {
                "settings": settings,
                "algorithm": algorithm,
                "numpy_rng": np.random.get_state(),
                "python_rng": random.getstate(),
            }
        )
    finally:
        algorithm.problem = problem
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_bytes(blob)
    tmp.replace(path)


def load_checkpoint(path: Path, settings: dict[str, object], fail: Fail) -> Any:
    """The algorithm of a checkpoint, with the RNG states restored; ``settings`` must match.

    ``fail("resume", path, rule)`` raises the caller's own error.
    """
    try:
        state = pickle.loads(path.read_bytes())
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError) as err:
        fail("resume", str(path), f"not a readable checkpoint ({err})")
    if not isinstance(state, dict) or state.get("settings") != settings:
        made = state.get("settings") if isinstance(state, dict) else None
        fail("resume", str(path), f"was made with {made}, not {settings}")
    np.random.set_state(state["numpy_rng"])
    random.setstate(state["python_rng"])
    return state["algorithm"]
