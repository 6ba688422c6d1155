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
    against_table2,
    paper_surrogates,
    r_matrix,
    scaled_minor_constraints,
    tune_lqr_weights,
)

# Table II of Gupta et al.: objectives R1..R3 (rows) and x1..x10 (rows) for 11 Pareto points.
TABLE2_F = np.array(
    [
        [0.555, 0.802, 0.764, 0.355, 0.105, 0.54, 0.429, 0.019, 0.434, 0.241, 0.021],
        [4.335, 4.638, 4.653, 4.721, 5.016, 4.631, 4.793, 5.563, 4.821, 4.775, 5.545],
        [7.611, 0.178, 0.252, 4.074, 5.486, 1.841, 2.606, 8.206, 0.840, 5.036, 8.164],
    ]
).T
TABLE2_X = np.array(
    [
        [0.445, 0.362, 0.355, 0.106, 0.124, 0.506, 0.079, 5.344, 0.296, 0.109, 5.344],
        [0.001, 0.000, 0.000, 0.000, 0.000, 0.002, 0.001, 0.018, 0.000, 0.001, 0.003],
        [1.021, 1.548, 1.548, 0.604, 0.569, 1.441, 0.637, 3.456, 1.561, 0.450, 3.335],
        [1.943, 1.127, 1.119, 0.560, 0.040, 1.692, 0.208, 7.068, 0.672, 0.554, 7.143],
        [9.927, 0.134, 0.133, 1.811, 1.195, 0.220, 0.760, 0.056, 0.039, 1.793, 0.005],
        [1.741, 0.283, 0.141, 0.084, 0.002, 0.004, 0.019, 0.001, 0.086, 0.019, 0.001],
        [0.026, 0.036, 0.034, 1.883, 2.182, 0.099, 1.673, 0.003, 0.043, 2.406, 0.003],
        [9.992, 9.995, 9.967, 9.986, 9.997, 9.999, 9.998, 9.999, 9.874, 9.991, 9.890],
        [1.291, 1.725, 1.814, 2.705, 3.863, 2.769, 2.778, 3.027, 2.743, 3.246, 2.757],
        [9.968, 9.488, 9.492, 9.798, 6.047, 9.272, 9.714, 9.759, 6.423, 9.973, 9.969],
    ]
).T


def test_paper_surrogates_reproduce_table2() -> None:
    """To the rounding of the printed coefficients: 3 decimals on terms up to x^2 = 100 leave
    about 0.1 (measured max 0.108)."""
    assert np.abs(paper_surrogates(TABLE2_X) - TABLE2_F).max() < 0.15


def test_table2_points_are_positive_definite() -> None:
    assert np.all(scaled_minor_constraints(TABLE2_X) <= 0.0)
    r = r_matrix(TABLE2_X[5])  # the paper's eq. 23
    assert r[0, 3] == 1.692 and r[2, 3] == 2.769 and np.linalg.eigvalsh(r).min() > 0


def test_nsga2_on_the_surrogates_is_seeded_feasible_and_as_good_as_table2() -> None:
    """At 100 x 100 the front reaches past Table II's best R1 and R3: the quadratic surrogates,
    fitted in the design box (diagonal 5-10, off-diagonal 0-2), even go negative outside it,
    which is why the chosen points must be re-simulated (route 1 of the issue)."""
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
    assert json.loads(out.with_suffix(".json").read_text())["seed"] == 0
    assert main(["sim", "--duration", "0.05", "--params", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["controller"] == "lqr"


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
