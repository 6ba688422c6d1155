"""Knee impedance tuning (Khademi et al. 2018, sections V-VII): decoding, search, outputs.

Budgets are tiny (4 islands, 2 generations, 0.02 s walks, mostly at 5 kHz): the tests check
behaviour (bounds, determinism, workers, resume, round trips), not the paper's fronts.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from exo_bringup import progress
from exo_bringup.cli import main
from exo_bringup.scenario import load_scenario
from exo_controllers.config import ControllerConfig
from exo_controllers.laws.impedance import SEARCH_DOMAIN, PeriodicProfile
from exo_controllers.settings import IMPEDANCE_PRESETS
from exo_core.errors import ParameterError
from exo_plant.config import PlantConfig
from exo_tuner.impedance.comparison import compare_fronts, load_front
from exo_tuner.impedance.evaluation import (
    FAILED_F,
    SCORE_FIELDS,
    ImpedanceTuningProblem,
    evaluate_many,
    objectives,
)
from exo_tuner.impedance.report import report, write_parameter_file
from exo_tuner.impedance.search import (
    TuneImpedanceResult,
    choose,
    eligible,
    rate_converged,
    tune_impedance,
)
from exo_tuner.impedance.settings import WALK, ImpedanceTuningConfig, walk_config
from exo_tuner.impedance.variables import (
    GAINS,
    PROFILES,
    decode,
    fit_profile_to_domain,
    n_variables,
    profile_range,
    variable_bounds,
)
from exo_tuner.optim.fronts import normalized_hypervolume

SMALL = ImpedanceTuningConfig(pop_size=4, generations=2, walk=walk_config(0.02, 2e-4), seed=3)


@pytest.fixture(scope="module")
def small_run() -> TuneImpedanceResult:
    return tune_impedance(SMALL)


def _same(a: TuneImpedanceResult, b: TuneImpedanceResult) -> bool:
    return (
        np.array_equal(a.f, b.f)
        and np.array_equal(a.x, b.x)
        and np.array_equal(a.scores, b.scores, equal_nan=True)
        and a.params == b.params
        and a.chosen == b.chosen
        and a.evaluations == b.evaluations
    )


def _within_table3(params: Any) -> bool:
    for name in PROFILES:
        low, high = SEARCH_DOMAIN[name]
        least, most = profile_range(getattr(params, name))
        if not (low <= least and most <= high):
            return False
    return all(SEARCH_DOMAIN[g][0] <= getattr(params, g) <= SEARCH_DOMAIN[g][1] for g in GAINS)


# --- decoding -------------------------------------------------------------------------------


def test_constant_decoding_is_log10_of_table3() -> None:
    p1 = IMPEDANCE_PRESETS["p1"]
    x = np.log10([p1.inertia[0], p1.damping[0], p1.stiffness[0], p1.lam_ic, p1.k_ic])
    params = decode(x, "constant")
    for name in (*PROFILES, *GAINS):
        assert np.asarray(getattr(params, name)) == pytest.approx(
            np.asarray(getattr(p1, name)), rel=1e-12
        )
    low, high = variable_bounds("constant")
    assert decode(low, "constant").lam_ic == 1.0 and decode(high, "constant").stiffness == (6e4,)
    assert n_variables("constant") == 5 and n_variables("spline", 10) == 32  # the paper's 32


def test_a_spline_inside_the_domain_is_left_alone() -> None:
    knots = (1000.0, 1200.0, 1100.0, 900.0)
    assert fit_profile_to_domain(knots, 1.0, 6.0e4) == knots
    assert fit_profile_to_domain((7.0,), 1.0, 6.0e4) == (7.0,)


def test_an_overshooting_spline_shrinks_to_the_domain_keeping_its_geometric_mean() -> None:
    knots = np.array([1.0, 1.0, 6.0e4, 1.0, 30.0, 1.0])
    assert profile_range(knots)[0] < 0.0  # the raw spline goes negative
    fitted = np.array(fit_profile_to_domain(knots, 1.0, 6.0e4))
    least, most = profile_range(fitted)
    assert least >= 1.0 and most <= 6.0e4
    assert least == pytest.approx(1.0, rel=1e-9)  # the largest shrink factor touches the bound
    assert np.mean(np.log(fitted)) == pytest.approx(np.mean(np.log(knots)), rel=1e-12)
    # The law's spline over a real stride has the same extrema (exact, not sampled).
    t = np.linspace(0.0, 1.15, 20001)
    dense = PeriodicProfile(tuple(fitted), 1.15).many(t)
    assert dense.min() >= least - 1e-9 and dense.max() <= most + 1e-9
    assert dense.min() == pytest.approx(least, rel=1e-4)


# --- the search -----------------------------------------------------------------------------


def test_objectives_are_finite_and_the_front_lies_within_table3(
    small_run: TuneImpedanceResult,
) -> None:
    r = small_run
    assert r.f.shape[1] == 3 and len(r.f) >= 1 and np.all(np.isfinite(r.f))
    assert np.all(r.scores[:, -1] == 0.0)  # no walk failed
    np.testing.assert_array_equal(r.f, objectives(r.scores))
    assert np.all(r.f[:, 1] < -9.9e4)  # -f2: the 100 kJ capacitor keeps nearly all its energy
    low, high = variable_bounds("constant")
    assert np.all((low <= r.x) & (r.x <= high))
    assert all(_within_table3(p) for p in r.params)
    assert 4 <= r.evaluations <= 8 and r.generations == 2
    assert 1 <= r.simulations <= r.evaluations
    assert r.evaluations_per_s > 0.0 and r.wall_time_s > 0.0
    assert 0 <= r.chosen < len(r.f)
    usable = np.isfinite(r.pseudo_weights[:, 0])  # eq. 34 over the eligible points
    np.testing.assert_allclose(r.pseudo_weights[usable].sum(axis=1), 1.0)
    assert usable[r.chosen]


def test_the_choice_takes_only_walks_that_are_walks() -> None:
    scores = np.array(
        [_row(0.0005, -336.0), _row(0.025, -183.0), _row(5.96, 13848.0), _row(0.04, 758.0)]
    )
    scores[:, 5] = [0.9, 0.9, -5.3, -12.0]  # knee minimum, degrees
    held = np.array([True, True, True, True])
    assert eligible(scores, held, SMALL).tolist() == [True, True, False, False]
    assert eligible(scores, ~held, SMALL).tolist() == [False] * 4
    loose = replace(SMALL, choose_max_f1_rad=10.0, choose_max_hyperextension_deg=20.0)
    assert eligible(scores, held, loose).tolist() == [True] * 4
    with pytest.raises(ParameterError, match="choose_max_f1_rad"):
        replace(SMALL, choose_max_f1_rad=0.0)


def test_same_seed_same_front_other_seed_other_front(small_run: TuneImpedanceResult) -> None:
    assert _same(tune_impedance(SMALL), small_run)
    other = tune_impedance(replace(SMALL, seed=4))
    assert other.x.shape != small_run.x.shape or not np.array_equal(other.x, small_run.x)


def test_two_workers_give_the_one_worker_front(small_run: TuneImpedanceResult) -> None:
    assert _same(tune_impedance(replace(SMALL, workers=2)), small_run)


def test_a_resumed_run_equals_an_uninterrupted_one(
    small_run: TuneImpedanceResult, tmp_path: Path
) -> None:
    ck = tmp_path / "search.ck"
    seen: list[tuple[int, int, int]] = []
    first = tune_impedance(replace(SMALL, generations=1), checkpoint=ck)
    resumed = tune_impedance(
        SMALL,
        resume=ck,
        progress=lambda p: seen.append((p.generation, p.evaluations, p.simulations)),
    )
    assert _same(resumed, small_run) and [g for g, _, _ in seen] == [2]
    # this process's walks only: at most the evaluations made since the checkpoint
    assert seen[0][2] == resumed.simulations <= resumed.evaluations - first.evaluations
    with pytest.raises(ParameterError, match="resume"):
        tune_impedance(replace(SMALL, seed=5), resume=ck)
    junk = tmp_path / "junk.ck"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(ParameterError, match="resume"):
        tune_impedance(SMALL, resume=junk)


def test_the_summary_is_strict_json_and_reads_back(
    small_run: TuneImpedanceResult, tmp_path: Path
) -> None:
    """A point that is not eligible has no pseudo-weights and a failed walk no scores: null in
    the summary, not NaN, which is no JSON (a new user's trial: jq refused the summary)."""
    weights = small_run.pseudo_weights.copy()
    weights[0] = np.nan
    scores = small_run.scores.copy()
    scores[-1, :-1], scores[-1, -1] = np.nan, 1.0
    run = replace(small_run, pseudo_weights=weights, scores=scores, evaluations_per_s=np.nan)
    doc = report(run)
    text = json.dumps(doc, allow_nan=False)  # raises on any NaN or infinity
    assert doc["front"][0]["pseudo_weight"] == [None, None, None]
    assert doc["front"][-1]["scores"]["f1_knee_rms_rad"] is None
    assert doc["front"][-1]["scores"]["failed"] is True and doc["evaluations_per_s"] is None
    path = tmp_path / "summary.json"
    path.write_text(text)
    front = load_front(path)  # tune compare reads it: null is NaN again
    assert np.isnan(front.f1[-1]) and np.isfinite(front.f1[0])


def test_a_candidate_walked_before_keeps_its_scores_and_is_not_walked_again() -> None:
    problem = ImpedanceTuningProblem(SMALL)
    rng = np.random.default_rng(7)
    a, b, c = problem.xl + (problem.xu - problem.xl) * rng.random((3, problem.n_var))
    first = problem.evaluate(np.array([a, b, a]), return_as_dictionary=True)
    assert problem.simulations == 2  # a twice in one generation: walked once
    again = problem.evaluate(np.array([b, c, a, c]), return_as_dictionary=True)
    assert problem.simulations == 3  # only c is new
    alone = evaluate_many([decode(row, SMALL.kind, SMALL.knots) for row in (a, b, c)], SMALL)
    np.testing.assert_array_equal(first["scores"], alone[[0, 1, 0]])  # to the bit
    np.testing.assert_array_equal(again["scores"], alone[[1, 2, 0, 2]])
    np.testing.assert_array_equal(again["F"], objectives(alone[[1, 2, 0, 2]]))
    near = a.copy()
    near[0] = np.nextafter(near[0], np.inf)  # one ulp away is another candidate
    problem.evaluate(near[None, :], return_as_dictionary=True)
    assert problem.simulations == 4


def test_spline_search_keeps_every_profile_within_table3() -> None:
    r = tune_impedance(replace(SMALL, kind="spline", seed=1))
    assert r.x.shape[1] == 32 and np.all(np.isfinite(r.f))
    for params in r.params:
        assert all(len(getattr(params, name)) == 10 for name in PROFILES)
        assert _within_table3(params)


# --- outputs --------------------------------------------------------------------------------


def test_the_parameter_file_loads_into_the_controller(
    small_run: TuneImpedanceResult, tmp_path: Path
) -> None:
    path = tmp_path / "knee.yaml"
    write_parameter_file(small_run.chosen_params, path)
    values = yaml.safe_load(path.read_text())["impedance"]["ros__parameters"]
    config = ControllerConfig.from_mapping(
        {"controller": "impedance", "model": "prosthesis3", **values}
    )
    assert config.settings.params() == small_run.chosen_params  # exact: full float precision


def test_cli_tunes_writes_and_the_file_reproduces_the_chosen_scores(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """At the paper's 20 kHz: ``exo sim --impedance FILE`` walks exactly the scored walk.

    Its progress is drawn as on a terminal (``progress.wanted``), so that its text is checked.
    """
    monkeypatch.setattr(progress, "wanted", lambda args, stream=None: True)
    out, png = tmp_path / "knee.yaml", tmp_path / "front.png"
    args = ["tune", "impedance", "--pop", "4", "--gen", "2", "--walk", "0.02", "--seed", "2"]
    assert main([*args, "--out", str(out), "--plot", str(png), "--json"]) == 0
    captured = capsys.readouterr()
    assert "gen 2/2" in captured.err and "best energy change" in captured.err
    summary = json.loads(captured.out)
    assert summary == json.loads(out.with_suffix(".json").read_text())
    assert summary["params_file"] == str(out) and "numpy" in summary["versions"]
    assert summary["settings"]["walk"]["control_period_s"] == 5e-5 and summary["seed"] == 2
    assert png.stat().st_size > 10_000
    chosen = summary["front"][summary["chosen"]]
    sim = ["sim", "--model", "prosthesis3", "--duration", "0.02", "--impedance", str(out)]
    assert main([*sim, "--json"]) == 0
    scores = json.loads(capsys.readouterr().out)["prosthesis"]
    for name in ("f1_knee_rms_rad", "f2_final_energy_j", "f3_hyperextension"):
        # The tuner simulates in batches: the same walk to rounding.
        assert scores[name] == pytest.approx(chosen["scores"][name], rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("kind", ["constant", "spline"])
def test_batched_walks_score_as_single_walks(kind: str) -> None:
    config = ImpedanceTuningConfig(kind=kind, knots=4, walk=walk_config(0.05, 5e-5))
    rng = np.random.default_rng(4)
    xl, xu = variable_bounds(kind, 4)
    params = [decode(rng.uniform(xl, xu), kind, 4) for _ in range(3)]
    batched = evaluate_many(params, config)
    single = evaluate_many(params, replace(config, batch=False))
    np.testing.assert_allclose(batched, single, rtol=1e-9, atol=1e-12)


# --- comparing fronts -----------------------------------------------------------------------


def test_compare_fronts_by_hand() -> None:
    constant = np.array([[1.0, -2.0, 1.0], [2.0, -1.0, 1.0], [3.0, -3.0, 0.0]])
    spline = np.array([[1.0, -2.0, 0.5], [2.0, -4.0, 0.0]])
    c = compare_fronts(constant, spline)
    assert c.n_points == (3, 2)
    # Spline's first point covers the constant's first two, its second the third: all three.
    assert c.dominated_points == (3, 0) and c.relative_coverage == (1.0, 0.0)
    assert c.paper_hypervolume == (pytest.approx(-4.0 / 3.0), pytest.approx(-0.5))
    assert c.normalized_hypervolume == normalized_hypervolume(constant, spline)
    assert c.normalized_hypervolume[1] > c.normalized_hypervolume[0] and c.hv_reference == 1.1
    table = c.format_table()
    assert "constant" in table and "100.0%" in table
    assert c.to_dict()["spline"]["dominated_points"] == 0
    same = compare_fronts(constant, constant)
    assert same.relative_coverage == (1.0, 1.0)  # weak domination: equal points cover
    with pytest.raises(ParameterError, match="F_a"):
        compare_fronts(np.zeros((0, 3)), spline)


def test_tune_compare_reads_two_runs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    constant = [[1.0, -2.0, 1.0], [2.0, -1.0, 1.0], [3.0, -3.0, 0.0]]
    spline = [[1.0, -2.0, 0.5], [2.0, -4.0, 0.0]]
    files = []
    for kind, front in (("constant", constant), ("spline", spline)):
        path = tmp_path / f"{kind}.json"
        path.write_text(json.dumps({"kind": kind, "front": [{"f": f} for f in front]}))
        files.append(str(path))
    assert main(["tune", "compare", *files, "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc == json.loads(json.dumps(compare_fronts(constant, spline).to_dict()))
    png = tmp_path / "fig9.png"
    assert main(["tune", "compare", *files, "--plot", str(png)]) == 0
    assert "100.0%" in capsys.readouterr().out and png.stat().st_size > 10_000
    # A missing or foreign file: one line, exit 2.
    assert main(["tune", "compare", files[0], str(tmp_path / "none.json")]) == 2
    assert "no such file" in capsys.readouterr().err
    (tmp_path / "bag.json").write_text('{"topics": []}')
    assert main(["tune", "compare", files[0], str(tmp_path / "bag.json")]) == 2
    assert "not a 'tune impedance' summary" in capsys.readouterr().err


def test_profile_range_is_that_of_scipys_periodic_spline() -> None:
    from scipy.interpolate import CubicSpline

    rng = np.random.default_rng(5)
    for n in (2, 3, 4, 10, 12):
        for _ in range(50):
            y = np.exp(rng.normal(0.0, 2.0, n))
            spline = CubicSpline(np.arange(n + 1.0), np.append(y, y[0]), bc_type="periodic")
            dense = spline(np.linspace(0.0, n, 20001))
            least, most = profile_range(y)
            scale = float(np.max(y))
            assert least <= dense.min() + 1e-9 * scale and most >= dense.max() - 1e-9 * scale
            assert least == pytest.approx(dense.min(), rel=1e-6, abs=1e-6 * scale)
            assert most == pytest.approx(dense.max(), rel=1e-6, abs=1e-6 * scale)


# --- the control-rate check ------------------------------------------------------------------


def _row(f1: float, energy: float, failed: float = 0.0) -> list[float]:
    return [f1, 0.0, 1e5 + energy, energy, 0.0, 0.0, 0.0, failed]


def test_rate_check_keeps_scores_that_hold_and_marks_the_rest() -> None:
    a = np.array([_row(0.01, -336.1), _row(0.04, 757.8), _row(0.02, -50.0), _row(0.01, 5.0)])
    b = np.array(
        [_row(0.0101, -336.2), _row(0.0014, -354.8), _row(0.02, -50.0, 1.0), _row(0.01, -4.0)]
    )
    # Agrees; gains only through the sampling; failed at the faster rate; within 10 J.
    assert rate_converged(a, b).tolist() == [True, False, False, True]
    weights = np.array([[0.5, 0.0, 0.5], [0.36, 0.15, 0.49], [0.4, 0.1, 0.5]])
    target = (0.36, 0.15, 0.49)
    assert choose(weights, target, np.array([True, True, True])) == 1
    assert choose(weights, target, np.array([True, False, True])) == 2
    assert choose(weights, target, np.array([False, False, False])) == 1  # none holds: all


def test_an_energy_gain_of_the_sampling_alone_is_caught() -> None:
    # A stiff knee with almost no target inertia and damping (I 0.1, b 1, k 60 000; Table III's
    # corner): at 20 kHz it chatters with r3 saturated on 93 % of the steps and gains over
    # 2 kJ; at 40 kHz the same impedance tracks to 0.3 mrad and drains, like P1.
    point = replace(
        IMPEDANCE_PRESETS["high"],
        inertia=(0.1,),
        damping=(1.0,),
        stiffness=(60000.0,),
        lam_ic=900.0,
        k_ic=3000.0,
    )
    config = ImpedanceTuningConfig()
    at_40k_config = replace(config, walk=replace(WALK, control_period_s=2.5e-5))
    at_20k = evaluate_many([point], config)
    at_40k = evaluate_many([point], at_40k_config)
    assert at_20k[0, 3] > 1000.0 and at_20k[0, 6] > 0.5  # energy change, r3 saturated share
    assert at_40k[0, 3] < -80.0 and at_40k[0, 6] < 0.01
    assert not rate_converged(at_20k, at_40k)[0]
    high = evaluate_many([IMPEDANCE_PRESETS["high"]], config)
    assert rate_converged(high, evaluate_many([IMPEDANCE_PRESETS["high"]], at_40k_config))[0]


def test_the_summary_reports_the_rate_check(small_run: TuneImpedanceResult, tmp_path: Path) -> None:
    assert small_run.rate_scores.shape == (len(small_run.f), len(SCORE_FIELDS))
    assert small_run.rate_converged[small_run.chosen] or not small_run.rate_converged.any()
    doc = report(small_run)
    assert doc["rate_check"]["factor"] == 2 and doc["rate_check"]["control_period_s"] == 1e-4
    assert all("rate_check_scores" in p and "rate_converged" in p for p in doc["front"])
    path = tmp_path / "run.json"
    path.write_text(json.dumps(doc))
    saved = load_front(path)
    assert np.array_equal(saved.f, small_run.f) and saved.kind == "constant"
    assert np.array_equal(saved.rate_converged, small_run.rate_converged)
    assert np.array_equal(saved.energy_change_j, small_run.scores[:, 3])
    off = tune_impedance(replace(SMALL, rate_check=0))
    assert off.rate_converged.all() and off.rate_scores.shape == (0, len(SCORE_FIELDS))
    assert np.array_equal(off.f, small_run.f)  # the search itself is the same
    with pytest.raises(ParameterError, match="rate_check"):
        replace(SMALL, rate_check=1)


def test_a_failed_walk_scores_worse_than_any_real_one() -> None:
    row = np.full(len(SCORE_FIELDS), np.nan)
    row[-1] = 1.0
    np.testing.assert_array_equal(objectives(row), [FAILED_F])


# --- bad input ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("change", "name"),
    [
        ({"pop_size": 0}, "pop_size"),
        ({"pop_size": 2}, "pop_size"),  # not more than the 2 elites
        ({"generations": 0}, "generations"),
        ({"knots": 2}, "knots"),
        ({"workers": 0}, "workers"),
        ({"kind": "linear"}, "kind"),
        ({"walk": walk_config(1e-4, 1e-4)}, "control_period_s"),  # not shorter than the walk
        ({"walk": PlantConfig(model="ssp4")}, "model"),
        ({"target_w": (0.5, 0.5)}, "target_w"),
        ({"target_w": (0.5, 0.6, 0.1)}, "target_w"),
        ({"seed": -1}, "seed"),
    ],
)
def test_bad_settings_name_themselves(change: dict[str, Any], name: str) -> None:
    with pytest.raises(ParameterError, match=name):
        replace(SMALL, **change)


@pytest.mark.parametrize(
    ("flags", "name"),
    [
        (["--pop", "0"], "pop_size"),
        (["--gen", "0"], "generations"),
        (["--knots", "2", "--kind", "spline"], "knots"),
        (["--workers", "0"], "workers"),
        (["--kind", "linear"], "kind"),
        (["--target-w", "a,b,c"], "target-w"),
        (["--walk", "-1"], "duration_s"),
        (["--control-period=-1e-4"], "control_period_s"),
    ],
)
def test_cli_refuses_bad_input_at_start(
    flags: list[str], name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "knee.yaml"
    assert main(["tune", "impedance", *flags, "--out", str(out)]) == 2
    assert name in capsys.readouterr().err and not out.exists()


# --- the walk from a scenario ---------------------------------------------------------------


def _front(summary: dict[str, Any]) -> list[dict[str, Any]]:
    return [{k: point[k] for k in ("f", "x", "params", "scores")} for point in summary["front"]]


def _tune(flags: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> Any:
    out = tmp_path / f"knee{len(list(tmp_path.iterdir()))}.yaml"
    assert main(["tune", "impedance", *flags, "--out", str(out), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_the_default_walk_is_the_scenario_loaders_and_p1s() -> None:
    """No --scenario walks prosthesis3 under its policy for 10 s, as prosthesis3_p1 does."""
    assert load_scenario(None, {"model": "prosthesis3", "duration_s": 10.0}).plant == WALK
    assert load_scenario("prosthesis3_p1").plant == WALK


def test_cli_walks_the_scenario_and_p1_gives_the_default_run(
    small_run: TuneImpedanceResult, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """SMALL by flags, with and without ``--scenario prosthesis3_p1`` (the defaults' walk)."""
    flags = ["--pop", "4", "--gen", "2", "--walk", "0.02", "--control-period", "2e-4"]
    plain = _tune([*flags, "--seed", "3"], tmp_path, capsys)
    p1 = _tune([*flags, "--seed", "3", "--scenario", "prosthesis3_p1"], tmp_path, capsys)
    assert _front(plain) == _front(p1) and plain["chosen"] == p1["chosen"]
    assert plain["settings"] == p1["settings"]
    assert [point["f"] for point in plain["front"]] == small_run.f.tolist()
    # A scenario's plant settings reach the walk: a fuller capacitor ends with more energy.
    scenario = tmp_path / "charged.yaml"
    scenario.write_text(
        "/**:\n  ros__parameters: {model: prosthesis3, duration_s: 0.02, control_period_s: 2.0e-4}"
        "\nplant:\n  ros__parameters: {capacitor_initial_v: 25.0}\n"
    )
    charged = _tune(
        ["--pop", "4", "--gen", "2", "--seed", "3", "--scenario", str(scenario)], tmp_path, capsys
    )
    assert charged["settings"]["walk"]["capacitor_initial_v"] == 25.0
    assert min(p["scores"]["f2_final_energy_j"] for p in charged["front"]) > max(
        p["scores"]["f2_final_energy_j"] for p in plain["front"]
    )


@pytest.mark.parametrize(
    ("scenario", "why"),
    [
        ("walker9_type1", "walks prosthesis3, not walker9"),
        ("pd.yaml", "tunes impedance, not pd"),
    ],
)
def test_cli_refuses_a_scenario_it_cannot_walk(
    scenario: str, why: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "pd.yaml").write_text(
        "/**:\n  ros__parameters: {model: prosthesis3}\npd:\n  ros__parameters: {}\n"
        "plant:\n  ros__parameters: {controller: pd}\n"
    )
    source = str(tmp_path / scenario) if scenario.endswith(".yaml") else scenario
    out = tmp_path / "knee.yaml"
    assert main(["tune", "impedance", "--scenario", source, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert why in err and len(err.strip().splitlines()) == 1 and not out.exists()
