"""walker9's optimal gait by direct collocation (exo gait optimize) and the packaged result."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from exo_bringup.cli import main
from exo_plant.references.walker9 import Walker9Reference, default_gait
from exo_tuner.errors import ExoTunerError
from exo_tuner.optim.gait import GaitProblem, GaitSettings, kkt_residual, read_gait

SMALL = GaitSettings(nodes=8, max_iter=15)


def test_gradient_and_sparse_jacobian_match_finite_differences() -> None:
    p = GaitProblem(SMALL)
    z = p.initial_guess()
    d = np.random.default_rng(0).normal(size=z.size) * 1e-6
    fd = (p.objective(z + d) - p.objective(z - d)) / 2.0
    assert p.gradient(z) @ d == pytest.approx(fd, rel=1e-5)
    jd = p.jacobian(z) @ d
    fd_c = (p.constraints(z + d) - p.constraints(z - d)) / 2.0
    assert np.abs(jd - fd_c).max() <= 1e-6 * np.abs(fd_c).max()


def test_the_last_node_closes_on_the_mirrored_first() -> None:
    """Node N is node 0 with right and left exchanged and the hip moved on by v T / 2."""
    p = GaitProblem(SMALL)
    x, u = p.unpack(p.initial_guess())
    xn, un = p._next(x, u)
    assert xn[-1, 0] == pytest.approx(x[0, 0] + 1.325 * 1.1396 / 2.0)
    assert xn[-1, 3:6].tolist() == x[0, 6:9].tolist() and un[-1, :3].tolist() == u[0, 3:].tolist()
    assert np.array_equal(xn[:-1], x[1:])


@pytest.mark.parametrize(("solver", "iterations"), [("slsqp", 40), ("trust-constr", 15)])
def test_a_short_solve_reduces_the_dynamics_residual(
    tmp_path: Path, solver: str, iterations: int
) -> None:
    out = tmp_path / "gait.csv"
    png = tmp_path / "gait.png"
    flags = ["gait", "optimize", "--nodes", "8", "--max-iter", str(iterations), "--out", str(out)]
    assert main([*flags, "--solver", solver, "--plot", str(png), "--json"]) == 0
    p = GaitProblem(SMALL)
    start = float(np.abs(p.constraints(p.initial_guess()) * np.tile(p.x_scale, 8)).max())
    x, u = read_gait(out)
    assert x.shape == (8, 18) and u.shape == (8, 6)
    end = float(np.abs(p.constraints(p.pack(x, u)) * np.tile(p.x_scale, 8)).max())
    assert end < 0.1 * start
    assert f"# solver: scipy.optimize.minimize(method='{solver.replace('slsqp', 'SLSQP')}'" in (
        out.read_text()
    )
    assert png.stat().st_size > 10_000


def test_packaged_gait_satisfies_the_dynamics_and_is_the_default() -> None:
    x, u = read_gait()
    settings = GaitSettings()
    p = GaitProblem(settings)
    assert x.shape == (settings.nodes, 18)
    violation = np.abs(p.constraints(p.pack(x, u)) * np.tile(p.x_scale, settings.nodes)).max()
    assert violation < 1e-6  # m, rad, m/s, rad/s: backward Euler holds at every node
    assert kkt_residual(p, p.pack(x, u)) < 1e-5  # converged (SLSQP: 2.6e-7)
    tracking, _ = p.terms(p.pack(x, u))
    assert tracking < p.terms(p.initial_guess())[0]  # tracks Winter better than the original
    assert default_gait() == "project" and Walker9Reference(1).gait == "project"
    ref = Walker9Reference(1)
    s = ref.sample_many(p.t)
    assert np.abs(s.q - x[:, :9]).max() < 1e-9  # the spline passes through the nodes
    assert np.abs(ref.feedforward_many(p.t) - u).max() < 1e-9


def test_bad_settings_are_refused() -> None:
    with pytest.raises(ExoTunerError, match="nodes"):
        GaitSettings(nodes=2)
    with pytest.raises(ExoTunerError, match="effort_weight"):
        GaitSettings(effort_weight=-1.0)
    with pytest.raises(ExoTunerError, match="solver"):
        GaitSettings(solver="ipopt")
