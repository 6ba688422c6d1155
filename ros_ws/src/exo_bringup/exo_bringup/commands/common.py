"""What every ``exo`` command shares: the scenario flags, the scenario, the score reports."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Callable, Mapping
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

from exo_controllers.registry import law_names
from exo_core.errors import ScenarioError
from exo_plant.gaits import ALL_REFERENCE_NAMES
from exo_plant.integrators import INTEGRATORS
from exo_plant.perturbation_kinds import KINDS
from exo_plant.registry import model_names

if TYPE_CHECKING:  # imported where used: ``exo --help`` imports no NumPy (test_cli_imports.py)
    from exo_bringup.scenario import Scenario
    from exo_controllers.config import ControllerConfig
    from exo_core.records import RunData

DEMO_BAG = "bags/demo.mcap"
# Flag -> the scenario parameter it sets (in every node that takes it).
_FLAG_KEYS = {
    "model": "model",
    "duration": "duration_s",
    "seed": "seed",
    "phases": "phases",
    "control_period": "control_period_s",
    "substeps": "substeps",
    "integrator": "integrator",
    "offset_std": "initial_offset_std_rad",
    "noise_std": "sensor_noise_std_rad",
    "effort_limit": "effort_limit_n_m",
    "subject_height": "subject_height_m",
    "subject_mass": "subject_mass_kg",
    "capacitor_v": "capacitor_initial_v",
    "gait": "gait",
    "mass_scale": "mass_scale",
    "perturbation": "kind",
    "rate": "real_time_factor",
}


def ensure_local_dds() -> None:
    """Discovery stays on this machine unless the caller chose otherwise; own domain per process."""
    from exo_core.ros.entry import keep_dds_local

    keep_dds_local("exo")
    os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))


def add_scenario_flags(p: argparse.ArgumentParser) -> None:
    """The scenario flags every running command takes (each over the --scenario file)."""
    g = p.add_argument_group("scenario")
    g.add_argument("--model", choices=model_names(), help="plant model (default ssp4)")
    g.add_argument(
        "--controller",
        choices=law_names(),
        help="controller, the one the plant asks (default: the plant section's controller, "
        "else the model's; a file whose only controller section is another is refused; any "
        "installed law, exo_controllers.registry)",
    )
    g.add_argument(
        "--duration", type=float, help="simulated seconds (default: the whole reference)"
    )
    g.add_argument("--seed", type=int, help="seed of every random draw (default 0)")
    g.add_argument(
        "--phases",
        type=int,
        help="consecutive phases of the reference (default 1; walker9: the cycles that cover "
        "--duration)",
    )
    g.add_argument("--control-period", type=float, help="control period, s (default 0.001)")
    g.add_argument(
        "--substeps",
        type=int,
        help="integrator steps per control period (default: the model's, 1; walker9 5 with "
        "RK4, 4 with rosenbrock)",
    )
    g.add_argument(
        "--integrator",
        choices=INTEGRATORS,
        help="rk4 (the reference; every model's default but walker9's) or rosenbrock "
        "(walker9's default: a compiled stiff step)",
    )
    g.add_argument("--offset-std", type=float, help="initial offset std, rad (default 0.01)")
    g.add_argument(
        "--noise-std", type=float, help="joint-angle sensor noise std, rad (default 0.0005)"
    )
    g.add_argument("--effort-limit", type=float, help="effort saturation, N m (default 500)")
    g.add_argument(
        "--mass-scale", type=float, help="controller model masses / plant masses (default 1)"
    )
    g.add_argument(
        "--perturbation",
        choices=KINDS,
        help="fore-aft hip-force perturbation (type1, type2: the paper's; step, impulse)",
    )
    g.add_argument("--subject-height", type=float, help="leg7 subject height, m (Contini)")
    g.add_argument("--subject-mass", type=float, help="leg7 subject mass, kg (Contini)")
    g.add_argument(
        "--scenario",
        help="a scenario: an installed one's name (exo_bringup's config/) or a ROS 2 parameter "
        "file, one section per node; the flags go over it",
    )
    g.add_argument("--params", type=Path, help="the same as --scenario FILE")
    g.add_argument(
        "--impedance",
        help="prosthesis3's impedance controller: a preset (high = Table V P1, low = a compliant "
        "knee, p1..p7 = Table V) or a YAML file of its parameters",
    )
    g.add_argument(
        "--capacitor-v", type=float, help="prosthesis3: capacitor voltage at t = 0 (default 20)"
    )
    g.add_argument(
        "--gait",
        choices=ALL_REFERENCE_NAMES,
        help="the model's reference by name. walker9: this project's collocation (project, "
        "default) or the original model's gait, at its stored states; NAME_spline: rates from a "
        "spline through the positions (the reading before 2026-12-23). leg7: out_and_back "
        "(default) or paper_load (Table 5's peak torques)",
    )
    p.add_argument("--json", action="store_true", help="machine-readable output")


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """The run of the flags: ``--scenario`` (or ``--params``), then each flag over it."""
    overrides = {
        key: getattr(args, flag)
        for flag, key in _FLAG_KEYS.items()
        if getattr(args, flag, None) is not None
    }
    scenario, params = getattr(args, "scenario", None), args.params
    if scenario and params:
        raise ScenarioError("--scenario and --params name the same thing: give one")
    source = scenario or params
    from exo_bringup.scenario import load_scenario

    return load_scenario(source, overrides, args.controller, getattr(args, "impedance", None))


def print_scores(table: Any, extra: Mapping[str, object]) -> None:
    """The run's facts, one a line, then the tracking table."""
    for key, value in extra.items():
        print(f"{key}: {value}")
    print(table.format_table())


def prosthesis_report(
    series: Any,
    args: argparse.Namespace,
    bag_plot: Path | None = None,
    ground_reaction: Any = None,
) -> dict[str, float]:
    """Prosthesis scores (printed unless --json) and the --plot figure."""
    from exo_scoring.prosthesis import DEFAULT_V_THRESHOLD_V, score_prosthesis

    v_th = getattr(args, "v_threshold", None)
    scores = score_prosthesis(series, DEFAULT_V_THRESHOLD_V if v_th is None else v_th)
    plot = getattr(args, "plot", None)
    if plot:
        from exo_scoring.plots import plot_prosthesis

        plot_prosthesis(series, Path(plot), ground_reaction, bag_plot)
    if not args.json:
        print()
        print("prosthesis (Khademi et al. 2018):")
        print(scores.format_table())
    return dict(scores.to_dict())


def warn_impedance(controller: ControllerConfig) -> None:
    """Accepted but doubtful impedance settings, on stderr (the nodes log the same lines)."""
    if controller.controller != "impedance":
        return
    from exo_controllers.laws.impedance import impedance_warnings
    from exo_plant.models import make_model
    from exo_plant.models.prosthesis3 import Prosthesis3Model

    robot = make_model(controller.model, controller.mass_scale)
    if not isinstance(robot, Prosthesis3Model):
        return  # building the law refuses it, saying why
    for line in impedance_warnings(
        controller.settings.params(), robot, controller.control_period_s
    ):
        print(f"warning: {line}", file=sys.stderr)


_NO_TABLE2 = (
    "walker9's Table 2 is left out: its feedback contributions need the controller's gain, "
    "which a bag does not hold (exo sim and exo run give it)"
)


def walker9_report(
    run: RunData, args: argparse.Namespace, controller: ControllerConfig | None
) -> dict[str, object]:
    """walker9 scores (printed unless --json): both fall times, RMS torques, Table 2.

    Table 2 needs the law's full-state gain ``K`` (``feedback_gain``); ``None`` (no Table 2)
    when the controller is not known, as for a bag.
    """
    from exo_scoring.walker9.feedback import feedback_gain
    from exo_scoring.walker9.scores import score_walker9

    gain = reference = None
    if controller is not None:
        gain = feedback_gain(controller, run.t_s[:-1])  # the samples commands answered
        if controller.gait:
            from exo_plant.references.walker9 import CYCLE_S as WALKER9_CYCLE_S
            from exo_plant.references.walker9 import Walker9Reference

            cycles = max(1, math.ceil(float(run.t_s[-1]) / WALKER9_CYCLE_S - 1e-9))
            reference = Walker9Reference(cycles, gait=controller.gait)
    scores = score_walker9(run, gain, reference=reference)
    if not args.json:
        print()
        print("walker9 (Nataraj & van den Bogert 2017):")
        print(scores.format_table())
    return scores.to_dict()


def report(
    run: RunData,
    args: argparse.Namespace,
    extra: Mapping[str, object],
    controller: ControllerConfig | None = None,
    prosthesis: Callable[[], Mapping[str, object]] | None = None,
) -> int:
    """The tracking table, then the model's own scores; with --json all in one document.

    ``prosthesis``: prints (unless --json) and returns prosthesis3's report, when the run is
    one; walker9 runs are recognised by their coordinates.
    """
    from exo_scoring.metrics import score
    from exo_scoring.walker9.series import is_walker9_run

    if prosthesis is not None:  # the knee's row: the torque on the link, not the drive input
        from exo_scoring.prosthesis import link_efforts

        run = link_efforts(run)
    table = score(run)
    walker9 = is_walker9_run(run)
    notes = list(run.notes)
    if walker9 and controller is None:
        notes.append(_NO_TABLE2)
    for note in notes:
        print(f"note: {note}", file=sys.stderr)
    if not args.json:
        print_scores(table, extra)
    out: dict[str, object] = {**extra, "scores": table.to_dict()}
    if notes:
        out["notes"] = notes
    if prosthesis is not None:
        out["prosthesis"] = prosthesis()
    if walker9:
        out["walker9"] = walker9_report(run, args, controller)
    if args.json:
        print(json.dumps(out, indent=2))
    import numpy as np

    if not np.isfinite(run.q_ref).any():
        print("exo: the tracking scores cannot be computed (no reference)", file=sys.stderr)
        return 4
    return 0


def report_bag(
    bag: Path,
    args: argparse.Namespace,
    extra: dict[str, object],
    controller: ControllerConfig | None = None,
) -> int:
    """Scores of a bag: the tracking table, and the model's own when the bag shows which.

    A capacitor (``/capacitor``) marks prosthesis3, the nine coordinates walker9; ``controller``
    is the one that ran, when known (``exo run``), for walker9's Table 2.
    """
    from exo_bag.reader import topic_counts
    from exo_scoring.from_bag import run_data_from_bag

    prosthesis = None
    if topic_counts(bag).get("/capacitor"):
        from exo_scoring.prosthesis import series_from_bag

        prosthesis = partial(prosthesis_report, series_from_bag(bag), args, bag)
    return report(run_data_from_bag(bag), args, extra, controller, prosthesis)


def add_where(p: argparse.ArgumentParser) -> None:
    """Where a tuner evaluates: local processes or an existing Dask cluster."""
    p.add_argument("--workers", type=int, default=1, help="evaluation processes (default 1)")
    p.add_argument(
        "--scheduler",
        help="evaluate on the running Dask distributed scheduler at this address "
        "(tcp://HOST:PORT; its workers need this environment) instead of local processes",
    )


def add_prosthesis_output(p: argparse.ArgumentParser) -> None:
    """prosthesis3's output flags (a plot, the voltage of eq. 23's penalty)."""
    g = p.add_argument_group("prosthesis3 output")
    g.add_argument(
        "--plot", help="PNG: knee angle against its reference, capacitor voltage, ground reaction"
    )
    g.add_argument("--v-threshold", type=float, help="voltage of eq. 23's penalty, V (default 15)")
