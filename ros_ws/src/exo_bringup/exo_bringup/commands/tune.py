"""``exo tune``: LQR weights (NSGA-II), the prosthesis impedance (NSBBO), fronts compared."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from exo_bringup import progress as bar
from exo_bringup.commands import common
from exo_tuner.errors import ExoTunerError

if TYPE_CHECKING:  # imported where used: ``exo --help`` imports no NumPy
    from exo_plant.config import PlantConfig


def cmd_tune_lqr_weights(args: argparse.Namespace) -> int:
    """NSGA-II on the paper's surrogates or on simulations; writes the chosen R for ``lqr``."""
    from exo_core.provenance import versions
    from exo_tuner.optim.lqr_weights import against_table2, default_budget, tune_lqr_weights

    scenario = common.scenario_from_args(args)
    if scenario.controller.controller != "lqr":
        raise ExoTunerError(f"tune lqr-weights tunes lqr, not {scenario.controller.controller}")
    pop, gen = default_budget(args.route)
    args.pop = pop if args.pop is None else args.pop
    args.gen = gen if args.gen is None else args.gen

    def progress(gen: int, evaluations: int, best: Any) -> None:
        best_text = " ".join(f"{v:.3f}" for v in best)
        update(
            gen, f"gen {gen}/{args.gen}  evals {evaluations}  best of each R1 R2 R3 [%] {best_text}"
        )

    with bar.progress("tune lqr-weights", args.gen, bar.wanted(args)) as update:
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
            bounds=args.bounds,
        )
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    chosen = [round(float(v), 6) for v in result.x[result.chosen]]
    out.write_text(yaml.safe_dump({"lqr": {"ros__parameters": {"R": chosen}}}))
    table2 = against_table2(result.f)
    table2_here = against_table2(result.f, result.table2)
    outside = result.outside_design_box
    report = {
        "route": result.route,
        "seed": result.seed,
        "pop_size": args.pop,
        "generations": args.gen,
        "bounds": result.bounds,
        "evaluations": result.evaluations,
        "objectives": ["nrmse_theta1_percent", "nrmse_theta2_percent", "nrmse_thetaA_percent"],
        "front": [
            {"f": [float(v) for v in f], "x": [float(v) for v in x], "outside_design_box": o}
            for f, x, o in zip(result.f, result.x, outside, strict=True)
        ],
        "chosen": result.chosen,
        "against_table2": {
            "table2_dominated_by_front": list(table2.table2_dominated),
            "front_dominated_by_table2": list(table2.front_dominated),
        },
        "against_table2_here": {
            "table2_f": [] if result.table2 is None else result.table2.tolist(),
            "table2_dominated_by_front": list(table2_here.table2_dominated),
            "front_dominated_by_table2": list(table2_here.front_dominated),
        },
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
        mark = ("  *" if outside[i] else "") + ("  <- chosen" if i == result.chosen else "")
        cells = "  ".join(f"{v:7.3f}" for v in f) + "  " + "  ".join(f"{v:6.3f}" for v in x)
        print(cells + mark)
    if result.doe is not None and result.resimulated is not None:
        print(
            f"design: {result.doe.runs} runs ({result.doe.center_points} centre points); "
            f"R^2 {', '.join(f'{v:.4f}' for v in result.doe.r2)}; adjusted "
            f"{', '.join(f'{v:.4f}' for v in result.doe.adjusted_r2)}"
        )
        import numpy as np

        gap = np.abs(result.resimulated - result.f).max(axis=0)
        print(f"surrogate vs re-simulated, max |difference| [%]: {np.round(gap, 3).tolist()}")
    print(table2.summary())
    here = f"against Table II's R under this route's objectives ({result.route})"
    print(table2_here.summary(here))
    print(
        f"outside the design's box (diagonal 5-10, off-diagonal 0-2; marked *): {sum(outside)} "
        f"of {len(outside)} points, whose errors the surfaces extrapolate"
        + (" (re-simulate them)" if result.route == "paper" else "")
    )
    print(f"chosen R written to {out} (use: ./exo run --params {out})")
    return 0


def cmd_tune_impedance(args: argparse.Namespace) -> int:
    """NSBBO over prosthesis3's knee impedance (Khademi eq. 28); writes the chosen point."""
    import numpy as np

    from exo_tuner.impedance.report import plot_front, report, write_parameter_file
    from exo_tuner.impedance.search import TuneProgress, tune_impedance
    from exo_tuner.impedance.settings import GENERATIONS, ImpedanceTuningConfig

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
        walk=impedance_walk(args),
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
        update(
            p.generation,
            f"gen {p.generation}/{p.generations}  evals {p.evaluations} "
            f"({p.simulations} walked)  "
            f"best f1 {p.best_f1_rad:.5f} rad  best energy change {p.best_energy_change_j:+.2f} J",
        )

    with bar.progress("tune impedance", config.generations, bar.wanted(args)) as update:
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
        f"evaluations: {result.evaluations} ({result.simulations} walked)   "
        f"{result.wall_time_s:.1f} s "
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


def impedance_walk(args: argparse.Namespace) -> PlantConfig:
    """The walk ``tune impedance`` scores every candidate on: the scenario's plant.

    ``--scenario`` (default: prosthesis3 under its policy, a 10 s walk), then ``--walk`` and
    ``--control-period`` over it. The search sets the impedance, so the scenario's impedance
    parameters are not used; it must be a prosthesis3 walk under ``impedance`` with no
    perturbation, the only runs the tuner's walk can be.
    """
    from exo_bringup.scenario import load_scenario
    from exo_tuner.impedance.settings import WALK_S

    overrides: dict[str, object] = {}
    if args.scenario is None:
        overrides = {"model": "prosthesis3", "duration_s": WALK_S}
    if args.walk is not None:
        overrides["duration_s"] = args.walk
    if args.control_period is not None:
        overrides["control_period_s"] = args.control_period
    scenario = load_scenario(args.scenario, overrides)
    where = scenario.source
    if scenario.plant.model != "prosthesis3":
        raise ExoTunerError(
            f"tune impedance walks prosthesis3, not {scenario.plant.model} ({where})"
        )
    if scenario.controller.controller != "impedance":
        raise ExoTunerError(
            f"tune impedance tunes impedance, not {scenario.controller.controller} ({where})"
        )
    if scenario.perturbed:
        raise ExoTunerError(
            f"tune impedance walks unperturbed, not with {scenario.perturbation.kind} ({where})"
        )
    return scenario.plant


def cmd_tune_compare(args: argparse.Namespace) -> int:
    """Table VII for two ``tune impedance`` runs (their JSON summaries)."""
    from exo_tuner.impedance.comparison import compare_fronts, load_front, plot_fronts
    from exo_tuner.optim.fronts import HV_REFERENCE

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


def cmd_tune_leg7_load(args: argparse.Namespace) -> int:
    """leg7's paper_load movement: fit, print ours beside Table 5's peaks, write the file."""
    from exo_plant.models.leg7 import Leg7Model
    from exo_tuner.optim.leg7_load import (
        PAPER_PEAK_TORQUES_N_M,
        fit_paper_load,
        to_yaml_text,
        worst_log_ratio,
    )

    if args.starts < 1:
        raise ExoTunerError(f"--starts must be >= 1, not {args.starts}")
    fit = fit_paper_load(Leg7Model(), args.seed, args.starts)  # Table 4's subject
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(to_yaml_text(fit))
    peaks = [r * p for r, p in zip(fit.ratios, PAPER_PEAK_TORQUES_N_M, strict=True)]
    if args.json:
        print(
            json.dumps(
                {
                    "period_s": fit.movement.period_s,
                    "peak_torque_nm": peaks,
                    "paper_peak_torque_nm": list(PAPER_PEAK_TORQUES_N_M),
                    "ratio": list(fit.ratios),
                    "out": str(out),
                }
            )
        )
        return 0
    print(f"leg7 paper_load: period {fit.movement.period_s:.4f} s, {args.starts} starts")
    print("joint  peak torque N m  [Table 5]  ratio")
    for j, (ours, paper, r) in enumerate(
        zip(peaks, PAPER_PEAK_TORQUES_N_M, fit.ratios, strict=True), start=1
    ):
        print(f"{j:5d}  {ours:15.3f}  [{paper:7.3f}]  {r:5.3f}")
    print(f"worst |log ratio| {worst_log_ratio(fit.ratios):.4f}; written to {out}")
    return 0


def add_parser(sub: Any) -> None:
    """Register ``tune`` on the ``exo`` subparsers ``sub``."""
    p = sub.add_parser("tune", help="tune controllers")
    tune = p.add_subparsers(dest="what", required=True)
    t = tune.add_parser("lqr-weights", help="NSGA-II over the 10 entries of the LQR's R (ssp4)")
    common.add_scenario_flags(t)
    t.add_argument(
        "--route",
        choices=("paper", "doe", "simulation"),
        default="paper",
        help="objectives: the paper's surfaces (eqs 24-26), surfaces fitted to a Box-Behnken "
        "design of simulations (re-simulated at the end), or simulations directly",
    )
    t.add_argument("--pop", type=int, help="population size (default 100; route simulation 40)")
    t.add_argument("--gen", type=int, help="generations (default 100; route simulation 30)")
    t.add_argument(
        "--bounds",
        choices=("paper", "design"),
        default="paper",
        help="the search's bounds: eq. 22's (default; Table II lies there) or the Box-Behnken "
        "design's box the surfaces were fitted in",
    )
    t.add_argument("--out", default="bags/lqr_weights.yaml", help="parameter file for the chosen R")
    t.add_argument("--plot", help="PNG of the front, pairwise, with the paper's Table II points")
    t.add_argument("--checkpoint", help="save the search after every generation to this file")
    t.add_argument("--resume", help="continue a search from a --checkpoint file")
    common.add_where(t)
    bar.add_quiet_flag(t)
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
    t.add_argument(
        "--scenario",
        help="the walk every candidate is scored on: a prosthesis3 scenario (an installed one's "
        "name or a parameter file; its plant settings: duration, control period, phases, seed, "
        "capacitor...); default: prosthesis3 under its policy, 10 s",
    )
    t.add_argument(
        "--walk", type=float, help="walk per evaluation, s (default: the scenario's; 10)"
    )
    t.add_argument(
        "--control-period",
        type=float,
        help="control period, s (default: the scenario's; prosthesis3's policy, 5e-5)",
    )
    t.add_argument(
        "--seed",
        type=int,
        default=0,
        help="seed of the search (default 0; the walk's: the scenario's)",
    )
    common.add_where(t)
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
    bar.add_quiet_flag(t)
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
    t = tune.add_parser(
        "leg7-load",
        help="leg7: fit the paper_load movement to Table 5's peak torques (the packaged one: "
        "--seed 2 --starts 8)",
    )
    t.add_argument("--seed", type=int, default=2, help="seed of the random starts (2)")
    t.add_argument("--starts", type=int, default=8, help="random starts (8)")
    t.add_argument("--out", default="bags/leg7_paper_load.yaml", help="the movement's file")
    t.add_argument("--json", action="store_true", help="machine-readable output")
    t.set_defaults(func=cmd_tune_leg7_load)
