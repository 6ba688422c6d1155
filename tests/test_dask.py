"""The tuners on a Dask distributed cluster (a LocalCluster on loopback) give the local fronts."""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from distributed import LocalCluster

from exo_bringup.cli import main
from exo_plant.config import PlantConfig
from exo_tuner.errors import ExoTunerError
from exo_tuner.impedance.search import tune_impedance
from exo_tuner.impedance.settings import ImpedanceTuningConfig, walk_config
from exo_tuner.optim import executors
from exo_tuner.optim.lqr_weights import tune_lqr_weights

PLANT = PlantConfig(duration_s=0.05, seed=1)
SMALL = ImpedanceTuningConfig(pop_size=4, generations=2, walk=walk_config(0.02, 2e-4), seed=3)


@pytest.fixture(scope="module")
def scheduler() -> Iterator[str]:
    """A scheduler and one two-thread worker in this process, over TCP on 127.0.0.1 only."""
    with LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=False,
        protocol="tcp://",
        host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        yield cluster.scheduler_address


def test_lqr_weights_on_the_cluster_equal_in_process_and_two_processes(scheduler: str) -> None:
    local = tune_lqr_weights("simulation", 2, pop_size=6, generations=2, plant_config=PLANT)
    remote = tune_lqr_weights(
        "simulation", 2, pop_size=6, generations=2, plant_config=PLANT, scheduler=scheduler
    )
    pool = tune_lqr_weights(
        "simulation", 2, pop_size=6, generations=2, plant_config=PLANT, workers=2
    )
    for other in (remote, pool):
        assert np.array_equal(other.f, local.f) and np.array_equal(other.x, local.x)
        assert other.evaluations == local.evaluations


def test_impedance_on_the_cluster_equals_in_process(scheduler: str) -> None:
    local = tune_impedance(SMALL)
    remote = tune_impedance(replace(SMALL, scheduler=scheduler))
    assert np.array_equal(remote.f, local.f) and np.array_equal(remote.x, local.x)


def test_an_unreachable_scheduler_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(executors, "CONNECT_TIMEOUT_S", 1.0)
    with (
        pytest.raises(
            ExoTunerError, match=r"cannot reach the Dask scheduler at tcp://127\.0\.0\.1:9"
        ),
        executors.evaluation_pool(1, "tcp://127.0.0.1:9"),
    ):
        pass


def test_the_command_line_takes_the_scheduler(
    scheduler: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    flags = ["tune", "lqr-weights", "--route", "simulation", "--pop", "6", "--gen", "1"]
    out = ["--duration", "0.05", "--out", str(tmp_path / "R.yaml"), "--json"]
    assert main([*flags, *out, "--scheduler", scheduler]) == 0
    remote = json.loads(capsys.readouterr().out)
    assert main([*flags, *out]) == 0
    assert json.loads(capsys.readouterr().out)["front"] == remote["front"]
