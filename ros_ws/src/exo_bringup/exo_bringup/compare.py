"""``exo compare``: every controller on one scenario, one bag each, Table 5 of Hasan & Dhingra.

Each controller runs the same plant configuration (reference, friction, seed) through the
in-process graph; the scores come from each bag alone. The table has the paper's layout: per
joint the max tracking error (deg), peak torque (N m) and peak power (W); per controller the
combined peak power (W) and the total energy (J, the absolute mechanical work of all joints), and
the paper's own numbers beside ours where it has them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from exo_bringup.graph import run_scenario
from exo_bringup.scenario import Scenario
from exo_scoring.from_bag import run_data_from_bag
from exo_scoring.metrics import score

# Hasan & Dhingra (2022) Table 5: per joint (max error deg, peak torque N m, peak power W), then
# (combined peak power W, total energy J).
PAPER_TABLE5: Mapping[str, tuple[tuple[tuple[float, float, float], ...], tuple[float, float]]] = {
    "fl_lqr": (
        (
            (0.370, 73.832, 65.405),
            (0.085, 156.716, 189.219),
            (0.396, 17.109, 44.195),
            (0.199, 77.294, 94.576),
            (0.520, 4.011, 7.534),
            (0.340, 6.086, 7.697),
            (0.442, 0.410, 0.947),
        ),
        (217.690, 87.63),
    ),
    "smc": (
        (
            (0.808, 69.583, 88.727),
            (0.128, 152.719, 215.516),
            (0.824, 16.709, 42.419),
            (0.577, 67.615, 91.368),
            (1.279, 4.140, 7.674),
            (0.730, 6.684, 6.931),
            (0.616, 0.4191, 0.981),
        ),
        (218.833, 201.1),
    ),
    "ctc": (
        (
            (0.067, 80.030, 112.400),
            (0.097, 261.700, 316.700),
            (0.093, 26.940, 38.780),
            (0.247, 59.550, 90.250),
            (0.453, 11.630, 11.080),
            (0.331, 8.905, 12.410),
            (1.563, 1.240, 3.534),
        ),
        (393.302, 146.5),
    ),
    "pid": (
        (
            (0.042, 127.000, 103.400),
            (0.028, 290.600, 209.500),
            (0.008, 18.360, 12.820),
            (0.093, 44.680, 26.060),
            (0.000, 14.760, 3.215),
            (0.003, 7.690, 3.244),
            (0.000, 2.190, 1.043),
        ),
        (276.400, 436.1),
    ),
}


def compare(scenarios: Sequence[Scenario], bag_dir: Path) -> dict[str, Any]:
    """Run each scenario (one a controller), score its bag: ``{controller: scores}`` and bags."""
    results: dict[str, Any] = {}
    for scenario in scenarios:
        name = scenario.controller.controller
        bag = bag_dir / f"{scenario.plant.model}_{name}.mcap"
        run_scenario(scenario, bag)
        results[name] = {"bag": str(bag), **score(run_data_from_bag(bag)).to_dict()}
    return results


def format_table5(results: Mapping[str, Any]) -> str:
    """The comparison as text, ours with the paper's value in brackets where it has one."""
    header = (
        f"{'controller':<10} {'joint':<20} {'max err [deg]':>22} {'peak tau [N m]':>22} "
        f"{'peak P [W]':>22}"
    )
    lines = [header, "-" * len(header)]
    for name, res in results.items():
        paper = PAPER_TABLE5.get(name)
        for j, (joint, js) in enumerate(res["joints"].items()):
            ref = paper[0][j] if paper is not None and j < len(paper[0]) else None
            cells = [js["max_abs_error_deg"], js["peak_torque_nm"], js["peak_power_w"]]
            text = [
                f"{_num(v)} ({ref[i]:.3g})" if ref is not None else _num(v)
                for i, v in enumerate(cells)
            ]
            lines.append(f"{name:<10} {joint:<20} {text[0]:>22} {text[1]:>22} {text[2]:>22}")
        overall = res["overall"]
        tail = paper[1] if paper is not None else None
        combined = _num(overall["combined_peak_power_w"])
        energy = _num(overall["total_work_j"])
        if tail is not None:
            combined += f" ({tail[0]:.4g})"
            energy += f" ({tail[1]:.4g})"
        lines.append(
            f"{name:<10} combined peak power [W]: {combined}   total energy [J]: {energy}   "
            f"steps unanswered: {overall['steps_unanswered']}"
        )
        lines.append("")
    lines.append("(paper, Hasan & Dhingra 2022 Table 5, in brackets)")
    return "\n".join(lines)


def _num(value: object) -> str:
    return "n/a" if value is None else f"{float(value):.4g}"  # type: ignore[arg-type]


def plot(results: Mapping[str, Any], path: Path) -> None:
    """Tracking error and torque per joint and controller, from the bags, as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    runs = {name: run_data_from_bag(Path(res["bag"])) for name, res in results.items()}
    first = next(iter(runs.values()))
    n = len(first.joint_names)
    fig, axes = plt.subplots(n, 2, figsize=(12, 2.0 * n), sharex=True, squeeze=False)
    for name, run in runs.items():
        err = np.degrees(run.q - run.q_ref)
        for j in range(n):
            axes[j][0].plot(run.t_s, err[:, j], label=name, lw=0.8)
            axes[j][1].plot(run.t_s, run.effort[:, j], label=name, lw=0.8)
    for j, joint in enumerate(first.joint_names):
        axes[j][0].set_ylabel(f"{joint}\nerror [deg]", fontsize=7)
        axes[j][1].set_ylabel("torque [N m]", fontsize=7)
    axes[0][0].legend(fontsize=7)
    axes[-1][0].set_xlabel("t [s]")
    axes[-1][1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
