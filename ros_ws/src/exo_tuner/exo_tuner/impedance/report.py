"""What a tuning run leaves: the chosen point's parameter file, the JSON summary, Fig. 3."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from exo_controllers.laws.impedance import ImpedanceParams
from exo_core.units import json_float
from exo_tuner.impedance.evaluation import OBJECTIVES, SCORE_FIELDS
from exo_tuner.impedance.search import TuneImpedanceResult
from exo_tuner.impedance.variables import GAINS, PROFILES, variable_names


def parameter_document(params: ImpedanceParams) -> dict[str, Any]:
    """The ``impedance`` node's parameter file: ``impedance: ros__parameters: {...}``.

    Full float precision (YAML keeps ``repr``), so a run of the file reproduces the scores.
    """
    values: dict[str, Any] = {name: [float(v) for v in getattr(params, name)] for name in PROFILES}
    values.update({name: float(getattr(params, name)) for name in GAINS})
    return {"impedance": {"ros__parameters": values}}


def write_parameter_file(params: ImpedanceParams, path: Path) -> None:
    """Write ``parameter_document(params)`` as YAML (``exo sim --impedance FILE`` loads it)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(parameter_document(params), sort_keys=False))


def report(result: TuneImpedanceResult, params_file: Path | None = None) -> dict[str, Any]:
    """The run as plain data (JSON): settings, front, choice, figures and versions."""
    from exo_core.provenance import versions

    cfg = result.config
    front = []
    for i in range(len(result.f)):
        params = result.params[i]
        score: dict[str, Any] = {
            k: json_float(v) for k, v in zip(SCORE_FIELDS, result.scores[i], strict=True)
        }
        score["failed"] = bool(result.scores[i][-1])
        front.append(
            {
                "f": [float(v) for v in result.f[i]],
                "x": [float(v) for v in result.x[i]],
                "params": parameter_document(params)["impedance"]["ros__parameters"],
                "scores": score,
                # null where the point was not eligible (NaN has no JSON)
                "pseudo_weight": [json_float(v) for v in result.pseudo_weights[i]],
                "rate_converged": bool(result.rate_converged[i]),
            }
        )
        if len(result.rate_scores):
            rate: dict[str, Any] = {
                k: json_float(v) for k, v in zip(SCORE_FIELDS, result.rate_scores[i], strict=True)
            }
            rate["failed"] = bool(result.rate_scores[i][-1])
            front[-1]["rate_check_scores"] = rate
    return {
        "kind": cfg.kind,
        "seed": cfg.seed,
        "settings": {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(cfg).items()},
        "objectives": list(OBJECTIVES),
        "variables": list(variable_names(cfg.kind, cfg.knots)),
        "front": front,
        "chosen": result.chosen,
        "rate_check": {
            "factor": cfg.rate_check,
            "control_period_s": cfg.walk.control_period_s / cfg.rate_check
            if cfg.rate_check
            else None,
            "converged_points": int(result.rate_converged.sum()),
        },
        "eligible_points": int(np.isfinite(result.pseudo_weights[:, 0]).sum()),
        "target_w": list(cfg.target_w),
        "generations": result.generations,
        "evaluations": result.evaluations,
        "simulations": result.simulations,
        "wall_time_s": result.wall_time_s,
        "evaluations_per_s": json_float(result.evaluations_per_s),
        "params_file": None if params_file is None else str(params_file),
        "versions": versions(),
    }


def plot_front(result: TuneImpedanceResult, path: Path) -> None:
    """Fig. 3's three projections of the front (PNG), the chosen point circled.

    Points whose scores did not hold at the faster control rate are drawn hollow.

    (a) ``E0 - f2`` (energy lost, J) against f1; (b) ``E0 - f2`` against f3; (c) f3 against f1.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = (result.scores[:, -1] == 0.0) & result.rate_converged
    shaky = (result.scores[:, -1] == 0.0) & ~result.rate_converged
    f1, lost, f3 = result.scores[:, 0], -result.scores[:, 3], result.scores[:, 4]
    panels = (
        (f1, lost, "f1: knee RMS error [rad]", "E0 - f2: energy lost [J]"),
        (f3, lost, "f3: hyperextension penalty", "E0 - f2: energy lost [J]"),
        (f1, f3, "f1: knee RMS error [rad]", "f3: hyperextension penalty"),
    )
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    c = result.chosen
    for ax, (a, b, xlabel, ylabel), tag in zip(axes, panels, "abc", strict=True):
        ax.scatter(a[ok], b[ok], s=14, label=f"front ({result.config.kind}, {int(ok.sum())})")
        if shaky.any():
            ax.scatter(
                a[shaky],
                b[shaky],
                s=14,
                facecolors="none",
                edgecolors="0.5",
                label=f"not at {result.config.rate_check}x the rate ({int(shaky.sum())})",
            )
        ax.scatter([a[c]], [b[c]], s=90, facecolors="none", edgecolors="k", label="chosen (eq. 34)")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_title(f"({tag})")
    axes[0].axhline(0.0, color="0.6", lw=0.8)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
