"""The papers' scenarios score as they did before the scenario/bringup restructuring (issue 12).

``golden/scores.json`` holds the ``exo sim --json`` report of each case, recorded with its
flags on the code before the change (commit edff150); a case that a scenario file describes
was recorded there with the flags equivalent to the file. Every later layout must reproduce
each number to 1e-12 (relative), from the flags and from the file, so a move that changes a
result is caught. Long runs (prosthesis3's whole 10 s at
20 kHz) are recorded too but only checked with ``EXO_GOLDEN_FULL=1``; the default check runs
their first 0.5 s.

``EXO_RECORD_GOLDEN=1 ./exo pytest tests/test_golden_scores.py`` rewrites the file (only on
purpose: the point of the file is that it does not change; ``-k NAME`` records one case).

walker9's reference became the collocation's stored states on 2026-12-23 (issue 16, item 1):
the cases recorded before run with ``--gait project_spline``, the reading they were recorded
with, and still give their numbers to 1e-12; the ``*_stored`` cases, recorded on that day
(commit after 272c4d3), hold the default reading's.

walker9's default integrator became the compiled Rosenbrock-W step later that day (issue 15,
item 1): every case recorded before runs with ``--integrator rk4`` and gives its numbers to
1e-12; the ``*_rosenbrock`` cases, recorded then (after ace6db8), hold the default's, and
``test_the_rosenbrock_scores_are_rk4s_within_the_stated_tolerance`` holds them to the ``_stored``
ones (RK4, the reference) within ``ROSENBROCK_TOLERANCE``.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import pytest

from exo_bringup.cli import main

GOLDEN = Path(__file__).parent / "golden" / "scores.json"
RTOL = 1e-12

CYCLE = "1.1396"  # s, one walker9 gait cycle
RK4 = ["--integrator", "rk4"]  # walker9's integrator before its compiled Rosenbrock step
SPLINE = ["--gait", "project_spline", *RK4]  # walker9's reading before 2026-12-23


@dataclass(frozen=True)
class Case:
    """A golden run: the flags it was recorded with, and the scenario file that describes it."""

    flags: list[str]
    scenario: list[str] | None = None  # --scenario NAME and flags over it; None: flags only
    long_run: bool = False


CASES: dict[str, Case] = {
    "ssp4_lqr": Case(["--model", "ssp4"], ["--scenario", "ssp4_lqr"]),
    **{
        f"leg7_{c}": Case(
            ["--model", "leg7", "--controller", c, "--offset-std", "0", "--noise-std", "0"],
            ["--scenario", "leg7_compare", "--controller", c, "--gait", "out_and_back"],
        )
        for c in ("fl_lqr", "pid", "ctc", "smc")
    },
    **{
        f"walker9_{name}{suffix}": Case(
            flags + extra, None if scenario is None else scenario + extra
        )
        for suffix, extra in (("", SPLINE), ("_stored", RK4), ("_rosenbrock", []))
        for name, (flags, scenario) in {
            "periodic_lqr": (["--model", "walker9"], None),
            **{
                kind: (["--model", "walker9", "--perturbation", kind], None)
                for kind in ("type1", "type2", "step", "impulse")
            },
            # The walker9 scenario files (10 cycles, exact sensors): their first cycle.
            **{
                f"{kind}_file_1_cycle": (
                    ["--model", "walker9", "--duration", CYCLE, "--offset-std", "0"]
                    + ["--noise-std", "0"]
                    + ([] if kind == "periodic_lqr" else ["--perturbation", kind]),
                    ["--scenario", f"walker9_{kind}", "--duration", CYCLE],
                )
                for kind in ("periodic_lqr", "type1", "type2", "step", "impulse")
            },
        }.items()
    },
    # ... and all of it.
    **{
        f"walker9_{kind}_file": Case(
            ["--model", "walker9", "--duration", "11.396", "--offset-std", "0", "--noise-std", "0"]
            + ([] if kind == "periodic_lqr" else ["--perturbation", kind])
            + SPLINE,
            ["--scenario", f"walker9_{kind}", *SPLINE],
            long_run=True,
        )
        for kind in ("periodic_lqr", "type1", "type2", "step", "impulse")
    },
    "prosthesis3_p1_0.5s": Case(
        ["--model", "prosthesis3", "--duration", "0.5"],
        ["--scenario", "prosthesis3_p1", "--duration", "0.5"],
    ),
    "prosthesis3_low_0.5s": Case(
        ["--model", "prosthesis3", "--impedance", "low", "--duration", "0.5"],
        ["--scenario", "prosthesis3_low", "--duration", "0.5"],
    ),
    "prosthesis3_p1": Case(
        ["--model", "prosthesis3"], ["--scenario", "prosthesis3_p1"], long_run=True
    ),
    "prosthesis3_low": Case(
        ["--model", "prosthesis3", "--impedance", "low"],
        ["--scenario", "prosthesis3_low"],
        long_run=True,
    ),
}


def sim_report(flags: list[str]) -> dict[str, object]:
    """``exo sim FLAGS --json``, run in this process."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["sim", *flags, "--json"]) == 0
    return json.loads(out.getvalue())  # type: ignore[no-any-return]


def assert_same(got: object, want: object, where: str = "") -> None:
    """Equal structure; numbers equal to ``RTOL`` (NaN equals NaN)."""
    if isinstance(want, dict):
        assert isinstance(got, dict) and set(got) == set(want), where
        for key in want:
            assert_same(got[key], want[key], f"{where}/{key}")
    elif isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), where
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            assert_same(g, w, f"{where}[{i}]")
    elif isinstance(want, float) and not isinstance(want, bool):
        assert isinstance(got, (int, float)), where
        if math.isnan(want):
            assert math.isnan(got), where
        else:
            assert got == pytest.approx(want, rel=RTOL, abs=1e-300), where
    else:
        assert got == want, where


def _golden() -> dict[str, object]:
    return json.loads(GOLDEN.read_text())  # type: ignore[no-any-return]


def test_golden_file_covers_every_case() -> None:
    if os.environ.get("EXO_RECORD_GOLDEN"):
        pytest.skip("recording")
    assert set(_golden()) == set(CASES)


def _check(name: str, args: list[str] | None) -> None:
    case = CASES[name]
    if args is None:
        pytest.skip("no scenario file describes it")
    if case.long_run and not os.environ.get("EXO_GOLDEN_FULL"):
        pytest.skip("a long run: EXO_GOLDEN_FULL=1 checks it")
    assert_same(sim_report(args), _golden()[name], name)


@pytest.mark.parametrize("name", sorted(CASES))
def test_flags_give_the_golden_scores(name: str) -> None:
    if os.environ.get("EXO_RECORD_GOLDEN"):
        golden = _golden() if GOLDEN.exists() else {}
        golden[name] = sim_report(CASES[name].flags)
        GOLDEN.write_text(json.dumps(golden, indent=1, sort_keys=True) + "\n")
        return
    _check(name, CASES[name].flags)


@pytest.mark.parametrize("name", sorted(n for n, c in CASES.items() if c.scenario is not None))
def test_scenario_files_give_the_golden_scores(name: str) -> None:
    _check(name, CASES[name].scenario)


# The Rosenbrock step's scores against RK4's (the ``_stored`` cases, 5 substeps), relative, per
# joint (RMS error, peak torque, work) and overall. Measured 2026-12-23 against RK4 at 20
# substeps (converged): the Rosenbrock step at its 4 substeps within 0.7 % in RMS error, RK4 at
# 5 within 5 %: RK4's own error sets the bound. In the pushed ``step`` cases the thrashing walk
# amplifies any error: RK4 at 5 substeps is 12.6 % off the converged RMS errors and 31 % off its
# peak power there, the Rosenbrock step 0.7 % and 1.4 %; those cases are held against the
# converged run instead (``exo_sim/test/test_walker9_integrators.py``).
ROSENBROCK_TOLERANCE = 0.15


def test_the_rosenbrock_scores_are_rk4s_within_the_stated_tolerance() -> None:
    golden = _golden()
    pairs = [n for n in CASES if n.endswith("_rosenbrock") and not n.startswith("walker9_step")]
    assert len(pairs) == 8
    for name in pairs:
        fast, ref = golden[name], golden[name.replace("_rosenbrock", "_stored")]
        assert isinstance(fast, dict) and isinstance(ref, dict)
        rel = ROSENBROCK_TOLERANCE
        a, b = fast["scores"], ref["scores"]
        assert a["overall"]["time_to_fall_s"] == b["overall"]["time_to_fall_s"], name
        assert a["overall"]["steps_total"] == b["overall"]["steps_total"], name
        for key in ("combined_peak_power_w", "total_work_j"):
            want = b["overall"][key]
            assert a["overall"][key] == pytest.approx(want, rel=rel), name
        for joint, scores in b["joints"].items():
            for key in ("rms_error_rad", "peak_torque_nm", "work_j"):
                got, want = a["joints"][joint][key], scores[key]
                assert got == pytest.approx(want, rel=rel, abs=1e-3), (
                    name,
                    joint,
                    key,
                )
