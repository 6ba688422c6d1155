"""LQR weight tuning: the paper's surrogates, the constraints, seeded NSGA-II, both routes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from exo_bringup.cli import main
from exo_core.errors import ParameterError
from exo_plant.config import PlantConfig
from exo_tuner.optim.lqr_weights import (
    DESIGN_HIGH,
    DESIGN_LOW,
    TABLE2_F,
    TABLE2_X,
    against_table2,
    default_budget,
    in_design_box,
    paper_surrogates,
    r_matrix,
    scaled_minor_constraints,
    tune_lqr_weights,
)


def test_paper_surrogates_reproduce_table2() -> None:
    """To the rounding of the printed coefficients: 3 decimals on terms up to x^2 = 100 leave
    about 0.1 (measured max 0.108)."""
    assert np.abs(paper_surrogates(TABLE2_X) - TABLE2_F).max() < 0.15


def test_table2_points_are_positive_definite() -> None:
    assert np.all(scaled_minor_constraints(TABLE2_X) <= 0.0)
    r = r_matrix(TABLE2_X[5])  # the paper's eq. 23
    assert r[0, 3] == 1.692 and r[2, 3] == 2.769 and np.linalg.eigvalsh(r).min() > 0


def test_nsga2_on_the_surrogates_is_seeded_feasible_and_as_good_as_table2() -> None:
    """At 100 x 100 the front reaches Table II's best R1 and R3 (the surrogates extrapolate
    outside the design box, so the chosen points must be re-simulated: route 1 of the issue)."""
    a = tune_lqr_weights("paper", seed=3, pop_size=100, generations=100)
    b = tune_lqr_weights("paper", seed=3, pop_size=100, generations=100)
    assert np.array_equal(a.f, b.f) and np.array_equal(a.x, b.x)
    assert np.all(scaled_minor_constraints(a.x) <= 0.0)
    assert a.f[:, 0].min() <= TABLE2_F[:, 0].min() + 0.1
    assert a.f[:, 2].min() <= TABLE2_F[:, 2].min() + 0.5
    c = tune_lqr_weights("paper", seed=4, pop_size=100, generations=100)
    assert not np.array_equal(a.f, c.f)


def test_nsga2_on_simulations_runs_batched() -> None:
    res = tune_lqr_weights(
        "simulation", seed=1, pop_size=4, generations=1, plant_config=PlantConfig(duration_s=0.1)
    )
    assert res.evaluations == 4 and np.all(np.isfinite(res.f))
    assert np.all(scaled_minor_constraints(res.x) <= 0.0)


def test_the_default_budget_reaches_table2_and_no_error_is_negative() -> None:
    """The default (100 x 100) leaves few of its points dominated by Table II, where 40 x 30
    left nearly all (measured 39 of 40 at seed 1; 12-16 of 100 at seeds 1-3 by default). The
    surfaces go negative outside the design box (30-40 of a 100 x 100 front did before the
    objectives were constrained): no front point has a negative error now. Table II lies wholly
    outside the box, and so does the front; both are marked."""
    assert default_budget("paper") == default_budget("doe") == (100, 100)
    assert default_budget("simulation") == (40, 30)
    res = tune_lqr_weights("paper", seed=1)
    assert res.evaluations == 100 * 100 and res.bounds == "paper"
    assert np.all(res.f >= 0.0)
    dominated = sum(against_table2(res.f).front_dominated)
    assert dominated <= 0.2 * len(res.f)
    small = tune_lqr_weights("paper", seed=1, pop_size=40, generations=30)
    assert sum(against_table2(small.f).front_dominated) >= 0.8 * len(small.f)
    # Table II's R under the same surfaces: what the route itself says of the paper's points.
    assert res.table2 is not None
    np.testing.assert_allclose(res.table2, paper_surrogates(TABLE2_X))
    assert not in_design_box(TABLE2_X).any() and all(res.outside_design_box)


def test_the_search_can_be_kept_inside_the_design_box() -> None:
    res = tune_lqr_weights("paper", seed=1, pop_size=20, generations=5, bounds="design")
    assert res.bounds == "design" and not any(res.outside_design_box)
    assert np.all(res.x >= DESIGN_LOW) and np.all(res.x <= DESIGN_HIGH)
    assert in_design_box(np.vstack((DESIGN_LOW, DESIGN_HIGH))).all()
    with pytest.raises(ParameterError, match="bounds"):
        tune_lqr_weights("paper", seed=1, pop_size=8, generations=1, bounds="box")


def test_bad_route() -> None:
    with pytest.raises(ParameterError, match="route"):
        tune_lqr_weights("guess", seed=0)


def test_cli_writes_a_parameter_file_the_lqr_loads(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out, png = tmp_path / "R.yaml", tmp_path / "front.png"
    args = ["tune", "lqr-weights", "--pop", "8", "--gen", "3", "--out", str(out), "--json"]
    assert main([*args, "--plot", str(png)]) == 0
    assert png.stat().st_size > 10_000
    report = json.loads(capsys.readouterr().out)
    assert report["params_file"] == str(out) and len(report["front"]) >= 1
    saved = json.loads(out.with_suffix(".json").read_text())
    assert saved["seed"] == 0 and saved["bounds"] == "paper"
    assert all("outside_design_box" in p for p in saved["front"])
    assert len(saved["against_table2_here"]["table2_f"]) == 11
    assert main(["sim", "--duration", "0.05", "--params", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["controller"] == "lqr"
    assert main(["tune", "lqr-weights", "--pop", "8", "--gen", "2", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "against Table II: the front dominates" in text
    assert "against Table II's R under this route's objectives (paper)" in text
    assert "outside the design's box (diagonal 5-10, off-diagonal 0-2; marked *):" in text


def test_a_resumed_run_equals_an_uninterrupted_one(tmp_path: Path) -> None:
    full = tune_lqr_weights("paper", seed=9, pop_size=20, generations=12)
    ck = tmp_path / "search.ck"
    tune_lqr_weights("paper", seed=9, pop_size=20, generations=5, checkpoint=ck)
    resumed = tune_lqr_weights("paper", seed=9, pop_size=20, generations=12, resume=ck)
    assert np.array_equal(resumed.f, full.f) and np.array_equal(resumed.x, full.x)
    assert resumed.evaluations == full.evaluations
    with pytest.raises(ParameterError, match="resume"):
        tune_lqr_weights("paper", seed=10, pop_size=20, generations=12, resume=ck)
    junk = tmp_path / "junk.ck"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(ParameterError, match="resume"):
        tune_lqr_weights("paper", seed=9, pop_size=20, generations=12, resume=junk)


def test_progress_counts_the_generations_done() -> None:
    """It said "gen 2/2" after the first population and ended at "gen 3/2" (pymoo's n_gen)."""
    seen: list[tuple[int, int]] = []
    tune_lqr_weights(
        "paper", seed=1, pop_size=8, generations=3, progress=lambda g, n, _: seen.append((g, n))
    )
    assert seen == [(1, 8), (2, 16), (3, 24)]


def test_a_front_is_compared_with_table2_by_dominance() -> None:
    """Slightly better than every Table II point dominates all 11; worse is dominated."""
    better = against_table2(TABLE2_F - 0.001)
    assert better.table2_dominated == (True,) * 11 and not any(better.front_dominated)
    worse = against_table2(TABLE2_F + 1.0)
    assert not any(worse.table2_dominated) and all(worse.front_dominated)
    same = against_table2(TABLE2_F)  # equal points do not dominate each other
    assert not any(same.table2_dominated)
    assert "dominates 11 of its 11 points; 0 of the front's 11" in better.summary()
