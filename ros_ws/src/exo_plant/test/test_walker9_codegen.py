"""The generated walker9 dynamics are current; with the partials they give the same forces.

What they compute is checked against Pinocchio through the kernel (``test_walker9_kernel``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from exo_plant.models import walker9_dynamics as dyn
from exo_plant.models.walker9 import NQ, Walker9Params
from exo_plant.models.walker9_codegen import main, source
from exo_plant.models.walker9_kernel import kernel_tables


def test_the_generated_module_is_what_the_generator_writes() -> None:
    assert Path(dyn.__file__).read_text() == source(), (
        "walker9_dynamics.py is not current: python -m exo_plant.models.walker9_codegen "
        "ros_ws/src/exo_plant/exo_plant/models/walker9_dynamics.py"
    )


def test_the_command_writes_the_module_or_says_in_one_line_why_not(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "walker9_dynamics.py"
    assert main([str(out)]) == 0
    assert out.read_text() == source()
    assert main([str(tmp_path / "no" / "such.py")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("walker9_codegen: cannot write") and err.count("\n") == 1
    assert main([str(tmp_path)]) == 1  # a directory


def test_with_the_partials_the_same_forces_and_the_velocity_derivatives() -> None:
    """``tau_v`` is the exact derivative of the contact and passive forces by ``qd`` (their
    Jacobians do not depend on it): central differences of those forces alone."""
    params = Walker9Params.from_yaml()
    tables, free = kernel_tables(params, True, True), kernel_tables(params, False, False)
    rng = np.random.default_rng(7)
    m1, m2, tau_q, tau_v = (np.zeros((NQ, NQ)) for _ in range(4))
    r1, r2 = np.zeros(NQ), np.zeros(NQ)

    def stiff(state: np.ndarray, u: np.ndarray) -> np.ndarray:
        dyn.mass_and_forces(tables, state, u, 0.0, m1, r1, tau_q, tau_v, False)
        with_them = r1.copy()
        dyn.mass_and_forces(free, state, u, 0.0, m1, r1, tau_q, tau_v, False)
        return with_them - r1

    for _ in range(20):
        x = np.concatenate(
            ([0.0, 0.9 + 0.1 * rng.normal()], 0.4 * rng.normal(size=NQ - 2), rng.normal(size=NQ))
        )  # some points below the ground, some above
        u, hip = 20.0 * rng.normal(size=6), 30.0 * rng.normal()
        dyn.mass_and_forces(tables, x, u, hip, m2, r2, tau_q, tau_v, True)
        want_q, want = tau_q.copy(), tau_v.copy()
        dyn.mass_and_forces(tables, x, u, hip, m1, r1, tau_q, tau_v, False)
        assert np.array_equal(m1, m2) and np.array_equal(r1, r2)
        assert np.array_equal(tau_q, want_q) and np.array_equal(tau_v, want)  # not touched
        scale = abs(want).max()  # the differences lose ~1e-5 N s to the rhs' size
        for j in range(NQ):
            e = np.zeros(2 * NQ)
            e[NQ + j] = 1e-6
            d = (stiff(x + e, u) - stiff(x - e, u)) / 2e-6
            np.testing.assert_allclose(d, want[:, j], rtol=1e-6, atol=1e-4 + 1e-8 * scale)
