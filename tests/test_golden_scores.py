"""The papers' scenarios score as they did before the scenario/bringup restructuring (issue 12).

``golden/scores.json`` holds the ``exo sim --json`` report of each scenario, recorded on the
code before the change (commit edff150). Every later layout must reproduce each number to 1e-12
(relative), so a move that changes a result is caught. Long runs (prosthesis3's whole 10 s at
20 kHz) are recorded too but only checked with ``EXO_GOLDEN_FULL=1``; the default check runs
their first 0.5 s.

``EXO_RECORD_GOLDEN=1 ./exo pytest tests/test_golden_scores.py`` rewrites the file (only on
purpose: the point of the file is that it does not change).
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
from pathlib import Path

import pytest

from exo_tuner.cli import main

GOLDEN = Path(__file__).parent / "golden" / "scores.json"
RTOL = 1e-12

# name -> (exo sim flags, long run)
SCENARIOS: dict[str, tuple[list[str], bool]] = {
    "ssp4_lqr": (["--model", "ssp4"], False),
    **{
        f"leg7_{c}": (
            ["--model", "leg7", "--controller", c, "--offset-std", "0", "--noise-std", "0"],
            False,
        )
        for c in ("fl_lqr", "pid", "ctc", "smc")
    },
    "walker9_periodic_lqr": (["--model", "walker9"], False),
    **{
        f"walker9_{kind}": (["--model", "walker9", "--perturbation", kind], False)
        for kind in ("type1", "type2", "step", "impulse")
    },
    "prosthesis3_p1_0.5s": (["--model", "prosthesis3", "--duration", "0.5"], False),
    "prosthesis3_low_0.5s": (
        ["--model", "prosthesis3", "--impedance", "low", "--duration", "0.5"],
        False,
    ),
    "prosthesis3_p1": (["--model", "prosthesis3"], True),
    "prosthesis3_low": (["--model", "prosthesis3", "--impedance", "low"], True),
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


def test_golden_file_covers_every_scenario() -> None:
    if os.environ.get("EXO_RECORD_GOLDEN"):
        pytest.skip("recording")
    assert set(_golden()) == set(SCENARIOS)


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_scenario_scores_are_the_golden_ones(name: str) -> None:
    flags, long_run = SCENARIOS[name]
    if os.environ.get("EXO_RECORD_GOLDEN"):
        golden = _golden() if GOLDEN.exists() else {}
        golden[name] = sim_report(flags)
        GOLDEN.write_text(json.dumps(golden, indent=1, sort_keys=True) + "\n")
        return
    if long_run and not os.environ.get("EXO_GOLDEN_FULL"):
        pytest.skip("a long run: EXO_GOLDEN_FULL=1 checks it")
    assert_same(sim_report(flags), _golden()[name], name)
