"""Every error exostack raises crosses a process boundary whole (workers of sweeps, tuners)."""

from __future__ import annotations

import pickle

import pytest

from exo_core.errors import (
    BagError,
    CommandError,
    EngineError,
    ExoError,
    ParameterError,
    ScenarioError,
    ScoringError,
)


@pytest.mark.parametrize(
    "error",
    [
        ParameterError("kp", [1.0], "must have 6 entries, one per joint"),
        CommandError("nan", "non-finite effort [nan]"),
        ScenarioError("unknown section 'plnat'"),
        EngineError("no compiled model"),
        BagError("truncated"),
        ScoringError("no samples"),
        ExoError("anything"),
    ],
)
def test_errors_survive_pickling(error: ExoError) -> None:
    back = pickle.loads(pickle.dumps(error))
    assert type(back) is type(error) and str(back) == str(error)
    assert vars(back) == vars(error)
