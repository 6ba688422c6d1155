"""The Q/R study (``exo sweep qr``): its plan, one real run per kind, the summary, Fig. 7."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from exo_bringup.cli import main
from exo_controllers.config import ControllerConfig
from exo_tuner import sweep
from exo_tuner.errors import ExoTunerError


def _result(controller: str, kind: str, seed: int, fall: float | None, fb: float = 10.0):
    return sweep.RunResult(controller, 1.0, kind, seed, 11.4, fall, fall, 100.0, fb)


def test_plan_is_the_papers_grid() -> None:
    runs = sweep.plan()
    assert len(runs) == 12 * 2 * 2 * 20
    assert {r.cycles for r in runs} == {10}
    assert runs[0].ratio == 0.001 and runs[-1].ratio == 10000.0
    with pytest.raises(ExoTunerError, match="must be finite and > 0"):
        sweep.plan([0.0])
    with pytest.raises(ExoTunerError, match="seeds"):
        sweep.plan([1.0], seeds=0)


def test_summary_counts_censored_falls_at_the_run_length() -> None:
    results = [
        _result("periodic_lqr", "type1", 0, 5.0),
        _result("periodic_lqr", "type1", 1, None),  # did not fall: 11.4 s, censored
        _result("periodic_lqr", "type2", 0, None, 8.0),
        _result("periodic_lqr", "type2", 1, None, 12.0),
        _result("pd", "type1", 0, 2.0),
        _result("pd", "type2", 0, 3.0, 90.0),
    ]
    lqr, pd = sweep.summarize(results)
    assert lqr.controller == "periodic_lqr" and pd.controller == "pd"
    assert lqr.fall_mean_s == pytest.approx(8.2) and lqr.fall_sd_s == pytest.approx(3.2)
    assert lqr.censored == 1 and lqr.feedback_mean_n_m == 10.0 and lqr.successful
    assert pd.type2_falls == 1 and not pd.successful
    table = sweep.format_table([lqr, pd])
    assert "1/2" in table and "LQR" in table and "PD" in table


def test_one_cycle_sweep_runs_and_draws_fig7(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    png = tmp_path / "fig7.png"
    flags = ["sweep", "qr", "--ratios", "1", "--seeds", "1", "--cycles", "1", "--workers", "1"]
    assert main([*flags, "--plot", str(png), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["runs"]) == 4 and len(out["summary"]) == 2
    lqr = next(r for r in out["summary"] if r["controller"] == "periodic_lqr")
    assert lqr["type2_falls"] == 0 and lqr["feedback_mean_n_m"] > 0.0
    assert png.stat().st_size > 10_000
    # the same runs twice give the same numbers (seeded, simulated time); one run alone through
    # Pinocchio agrees with its batched twin to the walk's amplified round-off
    runs = sweep.plan([1.0], seeds=1, cycles=1)
    again = {(r.controller, r.kind): r for r in sweep.run_chunk(runs)}
    for r in out["runs"]:
        assert again[r["controller"], r["kind"]].rms_feedback_n_m == r["rms_feedback_n_m"]
    single = sweep.run_one(sweep.SweepRun("periodic_lqr", 1.0, "type2", 0, 1))
    batched = again["periodic_lqr", "type2"]
    assert single.rms_feedback_n_m == pytest.approx(batched.rms_feedback_n_m, rel=1e-3)


def _sweep_json(capsys: pytest.CaptureFixture[str], *extra: str) -> dict[str, object]:
    flags = ["sweep", "qr", "--ratios", "1", "--seeds", "1", "--cycles", "1", "--workers", "1"]
    assert main([*flags, "--json", *extra]) == 0
    out: dict[str, object] = json.loads(capsys.readouterr().out)
    del out["wall_s"]
    return out


def test_the_study_takes_its_base_from_a_walker9_scenario(
    capsys: pytest.CaptureFixture[str],
) -> None:
    # walker9_periodic_lqr is the paper's simulation: the same runs, the same numbers
    from exo_bringup.scenario import load_scenario

    s = load_scenario("walker9_periodic_lqr")
    base = sweep.StudyBase(s.plant, s.controller, s.perturbation)
    paper, scenario = sweep.plan([1.0], 1, 1), sweep.plan([1.0], 1, 1, base=base)
    assert [sweep._configs(r) for r in paper] == [sweep._configs(r) for r in scenario]
    assert _sweep_json(capsys, "--scenario", "walker9_periodic_lqr") == _sweep_json(capsys)


def test_the_study_refuses_a_scenario_of_another_model(
    capsys: pytest.CaptureFixture[str],
) -> None:
    flags = ["sweep", "qr", "--ratios", "1", "--seeds", "1", "--cycles", "1"]
    assert main([*flags, "--scenario", "ssp4_lqr"]) == 2
    assert "the Q/R study runs walker9, not ssp4" in capsys.readouterr().err
    with pytest.raises(ExoTunerError, match="runs periodic_lqr and pd, not lqr"):
        sweep.StudyBase(sweep.PAPER_BASE.plant, ControllerConfig(controller="lqr", model="walker9"))


def test_a_bad_setting_in_a_worker_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A law's refusal raised in a worker process reaches the command whole (not a broken pool)."""
    scenario = tmp_path / "bad_pd.yaml"
    scenario.write_text(
        "/**:\n  ros__parameters: {model: walker9}\npd:\n  ros__parameters: {kp: [1.0]}\n"
        "plant:\n  ros__parameters: {controller: pd}\n"
    )
    flags = ["sweep", "qr", "--ratios", "1", "--seeds", "1", "--cycles", "1", "--workers", "2"]
    assert main([*flags, "--scenario", str(scenario)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert (
        err[-1] == "exo sweep: invalid parameter 'kp' = [1.0]: must have 6 entries, one per joint"
    )
