"""The plant's configuration bounds, and a model that diverges: refused or ended, said once."""

from __future__ import annotations

import numpy as np
import pytest

from exo_core.config import MAX_STEPS, STATE_LIMIT
from exo_core.errors import ParameterError
from exo_plant.config import PlantConfig, PlantNodeOptions
from exo_plant.plant_core import PlantCore, run_verdict


@pytest.mark.parametrize("duration", [1e300, MAX_STEPS * 0.001 + 1.0])
def test_a_run_past_its_step_bound_is_refused(duration: float) -> None:
    """``duration_s: 1e300`` overflowed ``round``; a long finite run asked for petabytes."""
    with pytest.raises(ParameterError, match=rf"'duration_s' = .*at most {MAX_STEPS} \(5000 s"):
        PlantConfig(duration_s=duration)


def test_a_run_at_its_step_bound_is_taken() -> None:
    assert PlantConfig(duration_s=MAX_STEPS * 0.001).duration_s == 5000.0


def test_a_whole_reference_past_the_bound_is_refused_under_phases() -> None:
    config = PlantConfig(control_period_s=1e-6, phases=20)  # 20 x 0.4 s at 1 MHz: 8e6 steps
    with pytest.raises(ParameterError, match=r"'phases' = .*at most 5000000"):
        PlantCore(config)


@pytest.mark.parametrize("key", ["sensor_noise_std_rad", "initial_offset_std_rad"])
@pytest.mark.parametrize("value", [1e300, 1.5, -0.1, float("nan")])
def test_noise_outside_its_range_is_refused(key: str, value: float) -> None:
    with pytest.raises(ParameterError, match=rf"'{key}' = .*: must be within \[0, 1\] rad"):
        PlantConfig(**{key: value})  # type: ignore[arg-type]


@pytest.mark.parametrize(("name", "hint"), [("/pd", "pd"), ("ns/pd", "pd"), ("p d", None)])
def test_the_first_controller_must_be_a_node_name(name: str, hint: str | None) -> None:
    """``controller:=/pd`` matched no answer's signature: every step was ``wrong_sender``."""
    with pytest.raises(ParameterError, match="must be a node's name") as refused:
        PlantNodeOptions(controller=name)
    assert (f"did you mean {hint!r}" in str(refused.value)) == (hint is not None)


@pytest.mark.parametrize("name", ["", "pd", "soft_pd", "_x1"])
def test_node_names_are_taken(name: str) -> None:
    assert PlantNodeOptions(controller=name).controller == name


def test_a_diverging_model_ends_the_run_at_its_last_usable_state() -> None:
    """ssp4 at zero effort with a 0.05 s period: the state leaves ``STATE_LIMIT``.

    The plant keeps the last usable state (and its step) and says when the next was not.
    """
    core = PlantCore(PlantConfig(control_period_s=0.05, duration_s=0.35, seed=1))
    while not core.done:
        before = core.step_index
        core.advance(None)
    assert core.diverged_ns == (before + 1) * core.dt_ns and core.step_index == before
    m = core.measure()
    assert m.t_ns == before * core.dt_ns
    assert np.isfinite(m.q_measured).all() and np.abs(m.qd).max() <= STATE_LIMIT
    verdict = core.verdict(1.0)
    assert verdict is not None and verdict.startswith(
        f"the model diverged at t={core.diverged_ns * 1e-9:.6g} s"
    )


def test_run_verdict_names_too_many_unanswered_steps_after_a_divergence() -> None:
    stats = {"answered": 5, "unanswered": 5}
    assert run_verdict(stats, 0.6) is None
    assert (run_verdict(stats, 0.4) or "").startswith("5 of 10 steps had no valid command")
    assert (run_verdict(stats, 0.6, 10**9) or "").startswith("the model diverged at t=1 s")


@pytest.mark.parametrize("rate", [1e-9, 5e3, -1.0, float("nan"), float("inf")])
def test_a_pace_no_run_keeps_is_refused(rate: float) -> None:
    """``--rate 1e-9`` was taken: twelve days a step."""
    with pytest.raises(ParameterError, match=r"must be 0 \(as fast as possible\) or within"):
        PlantNodeOptions(real_time_factor=rate)


@pytest.mark.parametrize("rate", [0.0, 1e-3, 1.0, 1e3])
def test_a_pace_in_range_is_taken(rate: float) -> None:
    assert PlantNodeOptions(real_time_factor=rate).real_time_factor == rate
