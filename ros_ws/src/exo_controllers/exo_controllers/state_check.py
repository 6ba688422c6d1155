"""Which measured states a controller may act on, and which efforts it may send (no rclpy).

A controller node takes ``/joint_states`` from anyone on the graph, so a state is checked
before the law sees it, and the law's answer before it is published. A refused state is not
answered (the plant counts it as unanswered, and only the plant's own states matter to it);
the node counts the refusal by reason, logs it (throttled) and reports the counts on
``/diagnostics``. The reasons are the keys of ``REASONS``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from exo_core.config import STATE_LIMIT
from exo_core.units import FloatArray

# STATE_LIMIT: |position| (rad or m) and |velocity| (rad/s or m/s) above which a state is
# refused. No model of this project comes near it (walker9's hip travels about 14 m in 11 s,
# its fastest joint turns at about 20 rad/s); a value beyond it is a broken or hostile sensor,
# and an effort computed from it (1e300 rad gives 1e302 N m) would be a silent guess. The plant
# stops a model whose state leaves it (a diverged integration): one definition, in exo_core.

REASONS = {
    "undecodable": "the message is not a JointState",
    "names": "joint names do not match the model's",
    "lengths": "position or velocity arrays do not match the names",
    "non_finite": "a position or velocity is NaN or infinite",
    "out_of_range": f"a position or velocity exceeds {STATE_LIMIT:g}",
    "non_finite_input": "a measured input of the law (ground reaction) is NaN or infinite",
    "non_finite_effort": "the law gave a NaN or infinite effort (its memory is reset)",
}


class Refusal(NamedTuple):
    """Why a state is refused: a key of ``REASONS`` and the details, for the log."""

    reason: str
    detail: str


def usable_state(
    names: Sequence[str],
    position: FloatArray,
    velocity: FloatArray,
    expected: Sequence[str],
) -> tuple[FloatArray, FloatArray] | Refusal:
    """``(q, qd)`` in ``expected``'s order, or why the state cannot be used.

    ``names`` may be in any order but must be ``expected``'s names, once each; ``position`` and
    ``velocity`` must have one value per name, finite and within ``STATE_LIMIT``.
    """
    if len(position) != len(names) or len(velocity) != len(names):
        return Refusal(
            "lengths",
            f"{len(names)} names, {len(position)} positions, {len(velocity)} velocities",
        )
    if tuple(names) == tuple(expected):
        q, qd = position, velocity
    else:
        if len(set(names)) != len(names) or set(names) != set(expected):
            return Refusal("names", f"{list(names)}, expected {list(expected)}")
        where = {n: i for i, n in enumerate(names)}
        order = [where[n] for n in expected]
        q, qd = position[order], velocity[order]
    # One chained comparison a value in the usual case, as Python floats (a few values: 2.4 us
    # where numpy's abs and max took 7.8, timeit): NaN fails it as a value past the limit does.
    lim = STATE_LIMIT
    if all(-lim <= v <= lim for v in q.tolist()) and all(-lim <= v <= lim for v in qd.tolist()):
        return q, qd
    if not (np.isfinite(q).all() and np.isfinite(qd).all()):
        return Refusal("non_finite", f"position {q.tolist()}, velocity {qd.tolist()}")
    return Refusal("out_of_range", f"position {q.tolist()}, velocity {qd.tolist()}")


def finite(values: FloatArray) -> bool:
    """Whether every value is finite (an effort before it is sent, a measured input).

    As Python floats: a few values, 0.9 us where numpy's ``isfinite().all()`` took 2.6 (timeit).
    """
    return all(map(math.isfinite, values.tolist()))
