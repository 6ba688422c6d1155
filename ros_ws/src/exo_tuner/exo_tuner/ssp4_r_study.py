"""Gupta et al.'s before/after on ssp4: the LQR with R = I against eq. 23's R, over seeds.

The paper (``gupta_lqr_weights_nsga2_ssp4``, section V) simulates the 4-DOF single-support model
under the gain-scheduled LQR with Q = I twice: with R = I, and with the R of eq. 23, "one random
set of optimal values taken from Table II (6th column)". It reports the normalized RMS errors of
phi, theta1, theta2 and thetaA: 0.79, 0.66, 7.38 and 11.44 % with R = I and 0.70, 1.17, 2.98
and 2.92 % with eq. 23's R. This study runs both on the same seeds (each seed draws the initial
offset and the sensor noise of the scenario's plant) and reports the mean and the spread of each
joint's normalized RMS error (``exo_scoring.metrics``: the RMS error over the reference's range,
in %) beside the paper's single figures.

Eq. 23 prints the full symmetric 4 x 4 matrix; it is passed whole (16 entries, row-major).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from exo_controllers.config import ControllerConfig
from exo_core.records import run_data_from_trajectory
from exo_plant.config import PlantConfig
from exo_scoring.metrics import score
from exo_sim.engine import Run, engine_for

R_EQ23 = (
    (0.506, 0.002, 1.441, 1.692),
    (0.002, 0.22, 0.004, 0.099),
    (1.441, 0.004, 9.999, 2.769),
    (1.692, 0.099, 2.769, 9.272),
)
"""Gupta et al., eq. 23: the R of Table II's 6th column, as printed."""

PAPER_NRMSE = {
    "identity": (0.79, 0.66, 7.38, 11.44),
    "eq23": (0.70, 1.17, 2.98, 2.92),
}
"""The paper's normalized RMS errors, %, of phi, theta1, theta2, thetaA (section V)."""


def r_of(case: str) -> tuple[float, ...]:
    """The R of ``case`` as the lqr's ``R`` parameter: the diagonal of I, or eq. 23 whole."""
    if case == "identity":
        return (1.0, 1.0, 1.0, 1.0)
    if case == "eq23":
        return tuple(v for row in R_EQ23 for v in row)
    raise ValueError(f"no such case: {case!r} (identity, eq23)")


@dataclass(frozen=True)
class CaseResult:
    """One R over the seeds.

    Attributes:
        case: ``identity`` or ``eq23``.
        joints: the joint names, in the model's order.
        nrmse_percent: seeds x joints, the normalized RMS errors.
        paper_percent: the paper's figure per joint.
    """

    case: str
    joints: tuple[str, ...]
    nrmse_percent: np.ndarray
    paper_percent: tuple[float, ...]

    @property
    def mean(self) -> np.ndarray:
        """Per joint, over the seeds."""
        return np.asarray(self.nrmse_percent.mean(axis=0))

    @property
    def spread(self) -> np.ndarray:
        """Per joint, the sample standard deviation over the seeds (0 for one seed)."""
        if len(self.nrmse_percent) < 2:
            return np.zeros(self.nrmse_percent.shape[1])
        return np.asarray(self.nrmse_percent.std(axis=0, ddof=1))


def run_study(
    seeds: int, plant: PlantConfig | None = None, controller: ControllerConfig | None = None
) -> list[CaseResult]:
    """Both cases on seeds ``plant.seed .. plant.seed + seeds - 1``.

    ``plant`` and ``controller`` are the base (default: the ssp4 scenario's, ``ssp4_lqr``);
    each run takes its seed and its case's R over them. The runs go to the fastest engine that
    takes them (``exo_sim.engine.engine_for``; its trajectories agree with the reference
    engine's, conformance-tested).
    """
    if seeds < 1:
        raise ValueError(f"seeds must be >= 1, not {seeds}")
    plant = plant if plant is not None else PlantConfig(model="ssp4")
    controller = controller if controller is not None else ControllerConfig.of("lqr", model="ssp4")
    results = []
    for case in ("identity", "eq23"):
        law = controller.with_settings(R=r_of(case))
        runs = [Run(replace(plant, seed=plant.seed + k), law) for k in range(seeds)]
        trajectories = engine_for(runs).run(runs)
        tables = [score(run_data_from_trajectory(t)) for t in trajectories]
        joints = tuple(j.name for j in tables[0].joints)
        values = np.array([[j.nrmse_percent for j in table.joints] for table in tables])
        results.append(CaseResult(case, joints, values, PAPER_NRMSE[case]))
    return results


def format_table(results: Sequence[CaseResult], seeds: int) -> str:
    """Per joint: each case's mean +- spread over the seeds, the paper's figure in brackets."""
    head = f"{'normalized RMS error [%]':<26}" + "".join(
        f"{('R = I' if r.case == 'identity' else 'R of eq. 23'):>26}" for r in results
    )
    lines = [head, f"{'(mean +- SD over ' + str(seeds) + ' seeds)':<26}" + " " * 26 * len(results)]
    for i, joint in enumerate(results[0].joints):
        cells = "".join(
            f"{f'{r.mean[i]:.2f} +- {r.spread[i]:.2f} [{r.paper_percent[i]:.2f}]':>26}"
            for r in results
        )
        lines.append(f"{joint:<26}{cells}")
    lines.append("[paper]: Gupta et al., section V (one run each)")
    return "\n".join(line.rstrip() for line in lines)


def to_dict(results: Sequence[CaseResult], seeds: int) -> dict[str, object]:
    """JSON-ready: per case and joint, the mean, the spread, every seed's value and the paper's."""
    return {
        "seeds": seeds,
        "cases": {
            r.case: {
                joint: {
                    "mean_percent": float(r.mean[i]),
                    "sd_percent": float(r.spread[i]),
                    "per_seed_percent": [float(v) for v in r.nrmse_percent[:, i]],
                    "paper_percent": r.paper_percent[i],
                }
                for i, joint in enumerate(r.joints)
            }
            for r in results
        },
    }
