"""The compiled gain-scheduled step equals numpy's eq. 17 to the bit (``scheduled_kernel``)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from exo_controllers.config import ControllerConfig, build_law
from exo_controllers.laws.lqr import ScheduledGainLaw
from exo_core.units import FloatArray


def _numpy_command(law: ScheduledGainLaw, k: int, q: FloatArray, qd: FloatArray) -> FloatArray:
    """The law's on-grid step as it was written in numpy before it was compiled."""
    q_t, qd_t, u_t = law.reference_table
    gain = law.gain_table[k]
    n = q.size
    return np.asarray(u_t[k] - gain[:, :n] @ (q - q_t[k]) - gain[:, n:] @ (qd - qd_t[k]))


@pytest.mark.parametrize(
    ("model", "controller"), [("ssp4", "lqr"), ("leg7", "lqr"), ("walker9", "periodic_lqr")]
)
def test_the_compiled_step_gives_numpys_bits(model: str, controller: str) -> None:
    """Random states about the reference at random grid rows: every command equal to the bit.

    Both products are BLAS's ``dgemv`` (numba's ``np.dot`` and numpy's ``@``), so this holds
    wherever numpy and scipy bring the same OpenBLAS kernels (their pinned wheels do).
    """
    law = build_law(ControllerConfig.of(controller, model=model))
    assert isinstance(law, ScheduledGainLaw)
    law.prepare()
    q_t, qd_t, _ = law.reference_table
    rng = np.random.default_rng(7)
    for _ in range(500):
        k = int(rng.integers(len(q_t)))
        q = q_t[k] + rng.normal(0.0, 0.05, q_t.shape[1])
        qd = qd_t[k] + rng.normal(0.0, 0.5, q_t.shape[1])
        got = law.command(k * law.grid_ns, q, qd)
        assert got.tobytes() == _numpy_command(law, k, q, qd).tobytes()


def test_a_reweighted_law_steps_on_its_own_gains() -> None:
    """``reweighted`` shares the reference, not the compiled step's tables of the old gains."""
    law = build_law(ControllerConfig.of("lqr", model="ssp4"))
    assert isinstance(law, ScheduledGainLaw)
    law.prepare()
    other = law.reweighted(law.q_weight * 10.0, law.r_weight)  # type: ignore[attr-defined]
    q_t, qd_t, _ = law.reference_table
    q, qd = q_t[40] + 0.01, qd_t[40] - 0.1
    t_ns = 40 * law.grid_ns
    assert other.command(t_ns, q, qd).tobytes() == _numpy_command(other, 40, q, qd).tobytes()
    assert other.command(t_ns, q, qd).tobytes() != law.command(t_ns, q, qd).tobytes()


def test_prepare_compiles_the_step_before_any_state_comes() -> None:
    """In a fresh process the compiled step exists once ``prepare`` returns (a node calls it at
    configure): numba's load or compile (0.4-1.5 s) must not fall inside step 0's wait."""
    probe = (
        "from exo_controllers.config import ControllerConfig, build_law\n"
        "from exo_controllers.laws.scheduled_kernel import scheduled_command\n"
        "law = build_law(ControllerConfig.of('lqr', model='ssp4'))\n"
        "before = len(scheduled_command.signatures)\n"
        "law.prepare()\n"
        "print(before, len(scheduled_command.signatures))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, timeout=300
    )
    assert out.stdout.split() == ["0", "1"]
