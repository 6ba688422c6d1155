"""``exo``: run, simulate, score, replay and benchmark exostack scenarios.

Configuration precedence: dataclass defaults < ``--params FILE.yaml`` (a ROS 2 parameter file:
``plant:`` / ``lqr:`` / ``pd:`` / ``/**:`` sections with ``ros__parameters``) < explicit flags.
Errors a user can act on print one line and exit non-zero, without a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Callable, Mapping, Sequence
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml

from exo_bringup.scenario import (
    Scenario,
    controller_names_in,
    find_scenario,
    load_scenario,
    read_sections,
)
from exo_controllers.config import CONTROLLER_NAMES, ControllerConfig
from exo_core.errors import ExoError
from exo_plant.models import MODEL_NAMES
from exo_plant.perturbation import KINDS, schedule
from exo_plant.plant_core import PlantCore
from exo_plant.references.walker9 import CYCLE_S as WALKER9_CYCLE_S
from exo_tuner.errors import ExoTunerError

if TYPE_CHECKING:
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


def _ensure_local_dds() -> None:
    """Discovery stays on this machine unless the caller chose otherwise; own domain per process."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))


def _add_scenario_flags(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("scenario")
    g.add_argument("--model", choices=MODEL_NAMES, help="plant model (default ssp4)")
    g.add_argument("--controller", choices=CONTROLLER_NAMES, help="controller (default lqr)")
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
        help="RK4 steps per control period (default: the model's, 1; walker9 5)",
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
        choices=("project", "original"),
        help="walker9: the reference gait, this project's collocation (default) or the original "
        "model's",
    )
    p.add_argument("--json", action="store_true", help="machine-readable output")


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """The run of the flags: ``--scenario`` (or ``--params``), then each flag over it."""
    overrides = {
        key: getattr(args, flag)
        for flag, key in _FLAG_KEYS.items()
        if getattr(args, flag, None) is not None
    }
    source = getattr(args, "scenario", None) or args.params
    return load_scenario(source, overrides, args.controller, getattr(args, "impedance", None))


def _print_scores(table: Any, extra: Mapping[str, object]) -> None:
    for key, value in extra.items():
        print(f"{key}: {value}")
    print(table.format_table())


def _prosthesis_report(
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


def _warn_impedance(controller: ControllerConfig) -> None:
    """Accepted but doubtful impedance settings, on stderr (the nodes log the same lines)."""
    if controller.controller != "impedance":
        return
    from exo_controllers.config import impedance_params
    from exo_controllers.laws.impedance import impedance_warnings
    from exo_plant.models import make_model
    from exo_plant.models.prosthesis3 import Prosthesis3Model

    robot = make_model(controller.model, controller.mass_scale)
    assert isinstance(robot, Prosthesis3Model)
    for line in impedance_warnings(
        impedance_params(controller), robot, controller.control_period_s
    ):
        print(f"warning: {line}", file=sys.stderr)


def _walker9_report(
    run: RunData, args: argparse.Namespace, controller: ControllerConfig | None
) -> dict[str, object]:
    """walker9 scores (printed unless --json): both fall times, RMS torques, Table 2.

    Table 2 needs the law's full-state gain ``K`` (``feedback_gain``); ``None`` (no Table 2)
    when the controller is not known, as for a bag.
    """
    from exo_scoring.walker9 import feedback_gain, score_walker9

    gain = reference = None
    if controller is not None:
        gain = feedback_gain(controller, run.t_s[:-1])  # the samples commands answered
        if controller.gait:
            from exo_plant.references.walker9 import Walker9Reference

            cycles = max(1, math.ceil(float(run.t_s[-1]) / WALKER9_CYCLE_S - 1e-9))
            reference = Walker9Reference(cycles, gait=controller.gait)
    scores = score_walker9(run, gain, reference=reference)
    if not args.json:
        print()
        print("walker9 (Nataraj & van den Bogert 2017):")
        print(scores.format_table())
    return scores.to_dict()


def _report(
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
    from exo_scoring.walker9 import is_walker9_run

    if prosthesis is not None:  # the knee's row: the torque on the link, not the drive input
        from exo_scoring.prosthesis import link_efforts

        run = link_efforts(run)
    table = score(run)
    if not args.json:
        _print_scores(table, extra)
    out: dict[str, object] = {**extra, "scores": table.to_dict()}
    if prosthesis is not None:
        out["prosthesis"] = prosthesis()
    if is_walker9_run(run):
        out["walker9"] = _walker9_report(run, args, controller)
    if args.json:
        print(json.dumps(out, indent=2))
    return 0


def cmd_sim(args: argparse.Namespace) -> int:
    """Headless run (no ROS): the same cores in a plain loop."""
    from exo_core.records import run_data_from_trajectory
    from exo_sim.headless import simulate

    scenario = scenario_from_args(args)
    plant, controller, pert = scenario.plant, scenario.controller, scenario.perturbation
    _warn_impedance(controller)
    duration = PlantCore(plant).n_steps * plant.control_period_s
    traj = simulate(plant, controller, hip_forces=schedule(pert, duration))
    extra: dict[str, object] = {
        "model": plant.model,
        "controller": controller.controller,
        "seed": plant.seed,
    }
    prosthesis = None
    if plant.model == "prosthesis3":
        from exo_scoring.prosthesis import series_from_trajectory

        grf = (traj.t_ns * 1e-9, traj.extras["grf_z_n"])
        prosthesis = partial(_prosthesis_report, series_from_trajectory(traj), args, None, grf)
    return _report(run_data_from_trajectory(traj), args, extra, controller, prosthesis)


def cmd_run(args: argparse.Namespace) -> int:
    """The in-process ROS graph, recorded to a bag, then scored from the bag alone."""
    _ensure_local_dds()
    from exo_bringup.graph import run_scenario

    scenario = scenario_from_args(args)
    plant, controller = scenario.plant, scenario.controller
    bag = Path(args.bag or str(scenario.recorder.get("bag_path") or "") or DEMO_BAG)
    result = run_scenario(scenario, bag)
    extra: dict[str, object] = {
        "bag": str(bag),
        "model": plant.model,
        "controller": controller.controller,
        "seed": plant.seed,
        "steps": result.steps,
    }
    return _report_bag(bag, args, extra, controller)


def _report_bag(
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

        prosthesis = partial(_prosthesis_report, series_from_bag(bag), args, bag)
    return _report(run_data_from_bag(bag), args, extra, controller, prosthesis)


def cmd_score(args: argparse.Namespace) -> int:
    """Score a bag from its contents alone."""
    return _report_bag(Path(args.bag), args, {"bag": args.bag})


def cmd_replay(args: argparse.Namespace) -> int:
    """Publish a bag's messages on their topics in recorded order."""
    _ensure_local_dds()
    from exo_bag.nodes.replay_node import replay_bag

    counts = replay_bag(Path(args.bag), rate=args.rate, topics=args.topics)
    if args.json:
        print(json.dumps({"bag": args.bag, "published": counts}, indent=2))
    else:
        for topic, n in sorted(counts.items()):
            print(f"{topic}: {n} messages")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    """Every listed controller on the same scenario, one bag each, Table 5 layout."""
    _ensure_local_dds()
    from exo_bringup.compare import compare, format_table5, plot

    spec = args.controllers
    if spec is None:  # the scenario's controller sections, else Table 5's four
        source = args.scenario or args.params
        present = controller_names_in(read_sections(find_scenario(source))) if source else []
        spec = ",".join(present) or "fl_lqr,pid,ctc,smc"
    names = [n.strip() for n in spec.split(",") if n.strip()]
    unknown = [n for n in names if n not in CONTROLLER_NAMES]
    if not names or unknown:
        raise ExoTunerError(f"--controllers {spec!r}: choose from {', '.join(CONTROLLER_NAMES)}")
    # The paper's comparison starts on the trajectory with perfect sensors: so do we, unless
    # the scenario or the flags say otherwise.
    if not (args.scenario or args.params):
        args.offset_std = 0.0 if args.offset_std is None else args.offset_std
        args.noise_std = 0.0 if args.noise_std is None else args.noise_std
    scenarios = []
    for name in names:
        args.controller = name
        scenarios.append(scenario_from_args(args))
    results = compare(scenarios, Path(args.bag_dir))
    plant = scenarios[0].plant
    if args.plot:
        plot(results, Path(args.plot))
    if args.json:
        print(json.dumps({"model": plant.model, "seed": plant.seed, "results": results}, indent=2))
    else:
        print(f"model: {plant.model}   seed: {plant.seed}   bags: {args.bag_dir}")
        print(format_table5(results))
    return 0


def cmd_tune_lqr_weights(args: argparse.Namespace) -> int:
    """NSGA-II on the paper's surrogates or on simulations; writes the chosen R for ``lqr``."""
    from exo_core.provenance import versions
    from exo_tuner.optim.lqr_weights import tune_lqr_weights

    scenario = scenario_from_args(args)
    if scenario.controller.controller != "lqr":
        raise ExoTunerError(f"tune lqr-weights tunes lqr, not {scenario.controller.controller}")

    def progress(gen: int, evaluations: int, best: Any) -> None:
        done = int(30 * gen / args.gen)
        bar = "#" * done + "." * (30 - done)
        best_text = " ".join(f"{v:.3f}" for v in best)
        print(
            f"\r[{bar}] gen {gen}/{args.gen}  evals {evaluations}  best R1 R2 R3 [%] {best_text}",
            end="" if gen < args.gen else "\n",
            file=sys.stderr,
            flush=True,
        )

    result = tune_lqr_weights(
        args.route,
        args.seed or 0,
        args.pop,
        args.gen,
        scenario.plant,
        progress=progress,
        checkpoint=Path(args.checkpoint) if args.checkpoint else None,
        resume=Path(args.resume) if args.resume else None,
        workers=args.workers,
        scheduler=args.scheduler,
        controller=scenario.controller,
    )
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    chosen = [round(float(v), 6) for v in result.x[result.chosen]]
    out.write_text(yaml.safe_dump({"lqr": {"ros__parameters": {"R": chosen}}}))
    report = {
        "route": result.route,
        "seed": result.seed,
        "pop_size": args.pop,
        "generations": args.gen,
        "evaluations": result.evaluations,
        "objectives": ["nrmse_theta1_percent", "nrmse_theta2_percent", "nrmse_thetaA_percent"],
        "front": [
            {"f": [float(v) for v in f], "x": [float(v) for v in x]}
            for f, x in zip(result.f, result.x, strict=True)
        ],
        "chosen": result.chosen,
        "params_file": str(out),
        "doe": None
        if result.doe is None
        else {
            "runs": result.doe.runs,
            "center_points": result.doe.center_points,
            "r2": result.doe.r2,
            "adjusted_r2": result.doe.adjusted_r2,
        },
        "resimulated": None if result.resimulated is None else result.resimulated.tolist(),
        "versions": versions(),
    }
    out.with_suffix(".json").write_text(json.dumps(report, indent=2))
    if args.plot:
        from exo_tuner.optim.lqr_weights import plot_front

        plot_front(result, args.plot)
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"route: {result.route}   seed: {result.seed}   evaluations: {result.evaluations}")
    head = (
        "  ".join(f"{h:>7}" for h in ("R1 [%]", "R2 [%]", "R3 [%]"))
        + "  "
        + "  ".join(f"{'x' + str(i):>6}" for i in range(1, 11))
    )
    print(head)
    for i, (f, x) in enumerate(zip(result.f, result.x, strict=True)):
        mark = "  <- chosen" if i == result.chosen else ""
        cells = "  ".join(f"{v:7.3f}" for v in f) + "  " + "  ".join(f"{v:6.3f}" for v in x)
        print(cells + mark)
    if result.doe is not None and result.resimulated is not None:
        print(
            f"design: {result.doe.runs} runs ({result.doe.center_points} centre points); "
            f"R^2 {', '.join(f'{v:.4f}' for v in result.doe.r2)}; adjusted "
            f"{', '.join(f'{v:.4f}' for v in result.doe.adjusted_r2)}"
        )
        gap = np.abs(result.resimulated - result.f).max(axis=0)
        print(f"surrogate vs re-simulated, max |difference| [%]: {np.round(gap, 3).tolist()}")
    print(f"chosen R written to {out} (use: ./exo run --params {out})")
    return 0


def cmd_tune_compare(args: argparse.Namespace) -> int:
    """Table VII for two ``tune impedance`` runs (their JSON summaries)."""
    from exo_tuner.optim.fronts import HV_REFERENCE
    from exo_tuner.optim.impedance_tuning import compare_fronts, load_front, plot_fronts

    a, b = load_front(Path(args.first)), load_front(Path(args.second))
    names = (a.kind, b.kind) if a.kind != b.kind else (f"{a.kind}-1", f"{b.kind}-2")
    reference = HV_REFERENCE if args.reference is None else args.reference
    result = compare_fronts(a.f, b.f, reference=reference, names=names)
    if args.plot:
        plot_fronts((a, b), names, Path(args.plot))
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
    else:
        print(result.format_table())
    return 0


def cmd_tune_impedance(args: argparse.Namespace) -> int:
    """NSBBO over prosthesis3's knee impedance (Khademi eq. 28); writes the chosen point."""
    from exo_tuner.optim.impedance_tuning import (
        GENERATIONS,
        ImpedanceTuningConfig,
        TuneProgress,
        plot_front,
        report,
        tune_impedance,
        write_parameter_file,
    )

    try:
        target_w = tuple(float(v) for v in args.target_w.split(","))
    except ValueError:
        raise ExoTunerError(
            f"--target-w {args.target_w!r}: need 3 comma-separated numbers"
        ) from None
    config = ImpedanceTuningConfig(
        kind=args.kind,
        knots=args.knots,
        pop_size=args.pop,
        generations=args.gen if args.gen is not None else GENERATIONS.get(args.kind, 1),
        walk_s=args.walk,
        control_period_s=args.control_period,
        seed=args.seed,
        workers=args.workers,
        scheduler=args.scheduler or "",
        target_w=target_w,  # type: ignore[arg-type]  # the config checks the length
        batch=not args.single,
        v_threshold_v=args.v_threshold,
        rate_check=args.rate_check,
        choose_max_f1_rad=args.choose_max_f1,
        choose_max_hyperextension_deg=args.choose_max_hyperextension,
    )

    def progress(p: TuneProgress) -> None:
        done = int(30 * p.generation / p.generations)
        bar = "#" * done + "." * (30 - done)
        print(
            f"\r[{bar}] gen {p.generation}/{p.generations}  evals {p.evaluations}  "
            f"best f1 {p.best_f1_rad:.5f} rad  best energy change {p.best_energy_change_j:+.2f} J"
            f"  {p.wall_time_s:.0f} s",
            end="" if p.generation < p.generations else "\n",
            file=sys.stderr,
            flush=True,
        )

    result = tune_impedance(
        config,
        progress=progress,
        checkpoint=Path(args.checkpoint) if args.checkpoint else None,
        resume=Path(args.resume) if args.resume else None,
    )
    out = Path(args.out)
    write_parameter_file(result.chosen_params, out)
    summary = report(result, out)
    out.with_suffix(".json").write_text(json.dumps(summary, indent=2))
    if args.plot:
        plot_front(result, Path(args.plot))
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    print(
        f"kind: {config.kind}   seed: {config.seed}   generations: {result.generations}   "
        f"evaluations: {result.evaluations}   {result.wall_time_s:.1f} s "
        f"({result.evaluations_per_s:.3g} evaluations/s)"
    )
    mean = "geometric mean of the knots" if config.kind == "spline" else ""
    print(
        f"{'f1 [rad]':>9} {'phi':>5} {'dE [J]':>9} {'f3':>9} {'I':>8} {'b':>8} {'k':>8} "
        f"{'Lam_IC':>8} {'K_IC':>8}  pseudo-weight {('(I, b, k: ' + mean + ')') if mean else ''}"
    )
    for i, (s, params) in enumerate(zip(result.scores, result.params, strict=True)):
        ibk = [
            np.exp(np.mean(np.log(getattr(params, n)))) for n in ("inertia", "damping", "stiffness")
        ]
        w = ", ".join(f"{v:.2f}" for v in result.pseudo_weights[i])
        mark = "  <- chosen" if i == result.chosen else ""
        failed = "  (walk failed)" if s[-1] else ""
        if config.rate_check and not result.rate_converged[i]:
            r = result.rate_scores[i]
            failed += f"  (at {config.rate_check}x the rate: dE {r[3]:+.1f} J, f1 {r[0]:.4f})"
        print(
            f"{s[0]:9.5f} {s[1]:5.2f} {s[3]:+9.2f} {s[4]:9.2e} "
            + " ".join(f"{v:8.4g}" for v in (*ibk, params.lam_ic, params.k_ic))
            + f"  ({w}){mark}{failed}"
        )
    if config.rate_check:
        held = int(result.rate_converged.sum())
        others = (
            "; the others' figures belong to the sampling (marked above)"
            if held < len(result.f)
            else ""
        )
        print(
            f"control-rate check: {held} of {len(result.f)} points keep their scores at "
            f"{config.rate_check}x the control rate{others}"
        )
    n_ok = int(np.isfinite(result.pseudo_weights[:, 0]).sum())
    print(
        f"eligible for the choice: {n_ok} of {len(result.f)} points (held at the faster rate, "
        f"f1 <= {config.choose_max_f1_rad:g} rad, hyperextension <= "
        f"{config.choose_max_hyperextension_deg:g} deg); pseudo-weights are over those"
    )
    print(
        f"chosen point (pseudo-weight closest to {config.target_w}) written to {out} "
        f"(use: ./exo sim --model prosthesis3 --impedance {out})"
    )
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """Real-time factors and the per-step cost split."""
    _ensure_local_dds()
    from exo_bringup.bench import run_bench

    scenario = scenario_from_args(args)
    plant, controller = scenario.plant, scenario.controller
    report = run_bench(plant, controller, repeats=args.repeats)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        for key, value in report.items():
            print(f"{key:<40} {value}")
    return 0


def cmd_gait_optimize(args: argparse.Namespace) -> int:
    """walker9's optimal periodic gait by direct collocation (Nataraj 2017, section 2.2)."""
    from exo_tuner.optim.gait import GaitProblem, GaitSettings, optimize_gait, plot_gait, write_gait

    settings = GaitSettings(
        nodes=args.nodes,
        grf_weight=args.grf_weight,
        effort_weight=args.effort_weight,
        max_iter=args.max_iter,
        solver=args.solver,
    )
    result = optimize_gait(settings)
    out = Path(args.out)
    write_gait(result, out)
    if args.plot:
        plot_gait(result, GaitProblem(settings), Path(args.plot))
    report = {
        "solver": result.solver,
        "message": result.message,
        "iterations": result.iterations,
        "objective": result.objective,
        "tracking": result.tracking,
        "effort": result.effort,
        "max_constraint_violation": result.max_violation,
        "optimality": result.optimality,
        "wall_s": round(result.wall_s, 1),
        "out": str(out),
    }
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        for key, value in report.items():
            print(f"{key:<26} {value}")
        print(
            f"to use it as walker9's reference: copy {out} to "
            "ros_ws/src/exo_plant/exo_plant/data/walker9_project_optimal_halfcycle.csv, make build"
        )
    return 0


def cmd_sweep_qr(args: argparse.Namespace) -> int:
    """Nataraj & van den Bogert's Q/R study: periodic LQR against its PD, Fig. 7."""
    import time

    from exo_tuner import sweep

    ratios = tuple(args.ratios) if args.ratios else sweep.PAPER_RATIOS
    runs = sweep.plan(ratios, args.seeds, args.cycles, gait=args.gait or "")
    workers = args.workers or (os.cpu_count() or 1)
    if not args.json:
        print(
            f"Q/R sweep: {len(ratios)} ratios x LQR, PD x type1, type2 x {args.seeds} seeds = "
            f"{len(runs)} runs of {args.cycles} cycles on {workers} worker(s)",
            file=sys.stderr,
        )

    def progress(done: int, total: int) -> None:
        if not args.json:
            print(f"  {done}/{total} runs, {time.perf_counter() - start:.0f} s", file=sys.stderr)

    start = time.perf_counter()
    results = sweep.run_sweep(runs, workers, progress, 1 if args.single else args.batch)
    wall = time.perf_counter() - start
    rows = sweep.summarize(results)
    if args.plot:
        sweep.plot_fig7(rows, Path(args.plot))
    if args.json:
        print(json.dumps({**sweep.to_dict(results, rows), "wall_s": wall, "workers": workers}))
    else:
        print(sweep.format_table(rows))
        print(
            f"time-to-fall: type 1, 20-SD hip-height rule; a run that did not fall counts with "
            f"its length ({args.cycles} cycles). Effort: type 2. Wall time {wall:.1f} s."
        )
        if args.plot:
            print(f"Fig. 7 written to {args.plot}")
    return 0


def _add_where(p: argparse.ArgumentParser) -> None:
    """Where a tuner evaluates: local processes or an existing Dask cluster."""
    p.add_argument("--workers", type=int, default=1, help="evaluation processes (default 1)")
    p.add_argument(
        "--scheduler",
        help="evaluate on the running Dask distributed scheduler at this address "
        "(tcp://HOST:PORT; its workers need this environment) instead of local processes",
    )


def _add_prosthesis_output(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("prosthesis3 output")
    g.add_argument(
        "--plot", help="PNG: knee angle against its reference, capacitor voltage, ground reaction"
    )
    g.add_argument("--v-threshold", type=float, help="voltage of eq. 23's penalty, V (default 15)")


def build_parser() -> argparse.ArgumentParser:
    """The ``exo`` argument parser."""
    parser = argparse.ArgumentParser(prog="exo", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("run", help="run the in-process ROS graph and record a bag")
    _add_scenario_flags(p)
    p.add_argument(
        "--bag",
        help=f"output MCAP bag (default: the scenario's recorder bag_path, else {DEMO_BAG})",
    )
    p.add_argument(
        "--rate", type=float, help="real-time factor; 0 = as fast as possible (the default)"
    )
    _add_prosthesis_output(p)
    p.set_defaults(func=cmd_run)
    p = sub.add_parser("sim", help="headless run, no ROS (same cores, same trajectory)")
    _add_scenario_flags(p)
    _add_prosthesis_output(p)
    p.set_defaults(func=cmd_sim)
    p = sub.add_parser("score", help="score a recorded bag")
    p.add_argument("bag")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    _add_prosthesis_output(p)
    p.set_defaults(func=cmd_score)
    p = sub.add_parser("replay", help="publish a bag's messages on their topics")
    p.add_argument("bag")
    p.add_argument("--rate", type=float, default=0.0, help="playback rate; 0 = as fast as possible")
    p.add_argument("--topics", nargs="+", help="only these topics")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=cmd_replay)
    p = sub.add_parser("compare", help="several controllers on one scenario (Table 5 layout)")
    _add_scenario_flags(p)
    p.add_argument(
        "--controllers",
        help="comma-separated controllers (default: the scenario's controller sections, else "
        "fl_lqr,pid,ctc,smc)",
    )
    p.add_argument("--bag-dir", default="bags/compare", help="where the bags go")
    p.add_argument("--plot", help="PNG of tracking error and torque per joint and controller")
    p.set_defaults(func=cmd_compare)
    p = sub.add_parser("tune", help="tune controllers")
    tune = p.add_subparsers(dest="what", required=True)
    t = tune.add_parser("lqr-weights", help="NSGA-II over the 10 entries of the LQR's R (ssp4)")
    _add_scenario_flags(t)
    t.add_argument(
        "--route",
        choices=("paper", "doe", "simulation"),
        default="paper",
        help="objectives: the paper's surfaces (eqs 24-26), surfaces fitted to a Box-Behnken "
        "design of simulations (re-simulated at the end), or simulations directly",
    )
    t.add_argument("--pop", type=int, default=40, help="population size (default 40)")
    t.add_argument("--gen", type=int, default=30, help="generations (default 30)")
    t.add_argument("--out", default="bags/lqr_weights.yaml", help="parameter file for the chosen R")
    t.add_argument("--plot", help="PNG of the front, pairwise, with the paper's Table II points")
    t.add_argument("--checkpoint", help="save the search after every generation to this file")
    t.add_argument("--resume", help="continue a search from a --checkpoint file")
    _add_where(t)
    t.set_defaults(func=cmd_tune_lqr_weights)
    t = tune.add_parser(
        "impedance", help="NSBBO over prosthesis3's knee impedance and gains (Khademi eq. 28)"
    )
    t.add_argument(
        "--kind",
        default="constant",
        metavar="{constant,spline}",
        help="constant I, b, k (5 variables) or periodic splines of --knots knots each "
        "(3 knots + 2 variables); default constant",
    )
    t.add_argument("--knots", type=int, default=10, help="spline knots per parameter (default 10)")
    t.add_argument("--pop", type=int, default=50, help="population size (default 50, Table IV)")
    t.add_argument(
        "--gen", type=int, help="generations (default: the paper's, 400 constant, 700 spline)"
    )
    t.add_argument("--walk", type=float, default=10.0, help="walk per evaluation, s (default 10)")
    t.add_argument(
        "--control-period", type=float, default=5e-5, help="control period, s (default 5e-5)"
    )
    t.add_argument("--seed", type=int, default=0, help="seed of the search (default 0)")
    _add_where(t)
    t.add_argument(
        "--target-w",
        default="0.36,0.15,0.49",
        help="pseudo-weights of the chosen point (eq. 34; default Table V's P3)",
    )
    t.add_argument("--v-threshold", type=float, default=15.0, help="eq. 23's V_th, V (default 15)")
    t.add_argument(
        "--rate-check",
        type=int,
        default=2,
        help="walk the front again at this many times the control rate and mark the points "
        "whose scores do not hold; 0: no check (default 2)",
    )
    t.add_argument(
        "--choose-max-f1",
        type=float,
        default=0.1,
        help="the chosen point's knee RMS error at most this, rad (default 0.1)",
    )
    t.add_argument(
        "--choose-max-hyperextension",
        type=float,
        default=10.0,
        help="and its hyperextension at most this, degrees (default 10)",
    )
    t.add_argument(
        "--single",
        action="store_true",
        help="simulate each candidate with the general headless loop, not the compiled walk",
    )
    t.add_argument(
        "--out", default="bags/impedance.yaml", help="parameter file of the chosen point"
    )
    t.add_argument("--plot", help="PNG of the front's pairwise projections (Fig. 3)")
    t.add_argument("--checkpoint", help="save the search after every generation to this file")
    t.add_argument("--resume", help="continue a search from a --checkpoint file")
    t.add_argument("--json", action="store_true", help="machine-readable output")
    t.set_defaults(func=cmd_tune_impedance)
    t = tune.add_parser(
        "compare", help="Table VII: two 'tune impedance' fronts (e.g. constant, spline) compared"
    )
    t.add_argument("first", help="JSON summary of a run (written next to its --out)")
    t.add_argument("second", help="JSON summary of the other run")
    t.add_argument(
        "--reference",
        type=float,
        help="hypervolume reference on the normalized axes, > 1 (default 1.1)",
    )
    t.add_argument("--plot", help="PNG: both fronts, energy lost against knee error (Fig. 9)")
    t.add_argument("--json", action="store_true", help="machine-readable output")
    t.set_defaults(func=cmd_tune_compare)
    p = sub.add_parser("gait", help="walker9's optimal gait")
    gaits = p.add_subparsers(dest="what", required=True)
    t = gaits.add_parser(
        "optimize", help="direct collocation, backward Euler, periodic (Nataraj 2017, s. 2.2)"
    )
    t.add_argument("--nodes", type=int, default=50, help="nodes per half cycle (50: 100/cycle)")
    t.add_argument("--grf-weight", type=float, default=1.0, help="weight of the GRF tracking")
    t.add_argument("--effort-weight", type=float, default=1.0, help="weight of the torque term")
    t.add_argument("--max-iter", type=int, default=1000, help="solver iterations (1000)")
    t.add_argument(
        "--solver",
        choices=("slsqp", "trust-constr"),
        default="slsqp",
        help="scipy's SLSQP (dense SQP, default) or trust-constr (sparse Jacobian)",
    )
    t.add_argument("--out", default="bags/walker9_gait.csv", help="CSV of the half cycle")
    t.add_argument("--plot", help="PNG: joint angles against Winter +- SD, stick figures")
    t.add_argument("--json", action="store_true", help="machine-readable output")
    t.set_defaults(func=cmd_gait_optimize)
    p = sub.add_parser("sweep", help="parameter studies")
    sweeps = p.add_subparsers(dest="what", required=True)
    t = sweeps.add_parser(
        "qr", help="walker9: periodic LQR and its PD over Q/R ratios (Nataraj 2017, Fig. 7)"
    )
    t.add_argument(
        "--model", choices=("walker9",), default="walker9", help="the study's model (walker9)"
    )
    t.add_argument(
        "--ratios", type=float, nargs="+", help="Q/R ratios (default: the paper's twelve)"
    )
    t.add_argument("--seeds", type=int, default=20, help="runs per perturbation type (20)")
    t.add_argument("--cycles", type=int, default=10, help="gait cycles per run (10)")
    t.add_argument(
        "--gait", choices=("project", "original"), help="the reference gait (default: project)"
    )
    t.add_argument("--workers", type=int, default=0, help="processes (default: all cores)")
    t.add_argument(
        "--batch", type=int, default=24, help="runs per lockstep chunk (closed-form dynamics)"
    )
    t.add_argument(
        "--single", action="store_true", help="one Pinocchio simulation per run, no batching"
    )
    t.add_argument("--plot", help="PNG of Fig. 7")
    t.add_argument("--json", action="store_true", help="machine-readable output")
    t.set_defaults(func=cmd_sweep_qr)
    p = sub.add_parser("bench", help="real-time factors and per-step costs")
    _add_scenario_flags(p)
    p.add_argument("--repeats", type=int, default=3, help="runs per measurement (best is kept)")
    p.set_defaults(func=cmd_bench)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except ExoError as err:
        print(f"exo {args.command}: {err}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into `head` and the like
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    sys.exit(main())
