"""``exo sweep qr``: Nataraj & van den Bogert's Q/R study."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

from exo_bringup import progress as bar
from exo_plant.gaits import GAIT_NAMES
from exo_plant.integrators import INTEGRATORS


def cmd_sweep_qr(args: argparse.Namespace) -> int:
    """Nataraj & van den Bogert's Q/R study: periodic LQR against its PD, Fig. 7."""
    import time

    from exo_bringup.scenario import load_scenario
    from exo_tuner import sweep

    base = sweep.PAPER_BASE
    if args.scenario is not None:
        scenario = load_scenario(args.scenario)
        base = sweep.StudyBase(scenario.plant, scenario.controller, scenario.perturbation)
    if args.integrator:
        from dataclasses import replace

        base = replace(base, plant=replace(base.plant, integrator=args.integrator))
    ratios = tuple(args.ratios) if args.ratios else sweep.PAPER_RATIOS
    runs = sweep.plan(ratios, args.seeds, args.cycles, gait=args.gait or "", base=base)
    workers = args.workers or (os.cpu_count() or 1)
    if not args.json:
        print(
            f"Q/R sweep: {len(ratios)} ratios x LQR, PD x type1, type2 x {args.seeds} seeds = "
            f"{len(runs)} runs of {args.cycles} cycles on {workers} worker(s)",
            file=sys.stderr,
        )

    start = time.perf_counter()
    with bar.progress("sweep qr", len(runs), bar.wanted(args)) as update:
        results = sweep.run_sweep(
            runs,
            workers,
            lambda done, total: update(done, f"{done}/{total} runs"),
            1 if args.single else args.batch,
        )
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


def cmd_sweep_ssp4_r(args: argparse.Namespace) -> int:
    """Gupta et al.'s before/after: ssp4's LQR with R = I and with eq. 23's R, over seeds."""
    from exo_bringup.scenario import load_scenario
    from exo_tuner import ssp4_r_study as study
    from exo_tuner.errors import ExoTunerError

    if args.seeds < 1:
        raise ExoTunerError(f"--seeds {args.seeds}: must be >= 1")
    scenario = load_scenario(args.scenario or "ssp4_lqr", controller="lqr")
    if scenario.plant.model != "ssp4":
        raise ExoTunerError(
            f"the study is ssp4's, not {scenario.plant.model}'s ({scenario.source})"
        )
    results = study.run_study(args.seeds, scenario.plant, scenario.controller)
    if args.json:
        print(json.dumps(study.to_dict(results, args.seeds), indent=2))
    else:
        first = scenario.plant.seed
        print(f"ssp4, lqr, Q = I, seeds {first}..{first + args.seeds - 1} ({scenario.source})")
        print(study.format_table(results, args.seeds))
    return 0


def add_parser(sub: Any) -> None:
    """Register ``sweep`` on the ``exo`` subparsers ``sub``."""
    p = sub.add_parser("sweep", help="parameter studies")
    sweeps = p.add_subparsers(dest="what", required=True)
    t = sweeps.add_parser(
        "qr", help="walker9: periodic LQR and its PD over Q/R ratios (Nataraj 2017, Fig. 7)"
    )
    t.add_argument(
        "--model", choices=("walker9",), default="walker9", help="the study's model (walker9)"
    )
    t.add_argument(
        "--scenario",
        help="the base of every run: a walker9 scenario (an installed one's name or a file); "
        "its plant and its controller's and perturbation's settings, with each run's law, Q/R, "
        "cycles, seed and perturbation kind over them (default: the paper's simulation, exact "
        "sensors from the gait's start)",
    )
    t.add_argument(
        "--ratios", type=float, nargs="+", help="Q/R ratios (default: the paper's twelve)"
    )
    t.add_argument("--seeds", type=int, default=20, help="runs per perturbation type (20)")
    t.add_argument("--cycles", type=int, default=10, help="gait cycles per run (10)")
    t.add_argument(
        "--gait",
        choices=GAIT_NAMES,
        help="the reference gait (default: project; NAME_spline: the spline reading)",
    )
    t.add_argument(
        "--integrator",
        choices=INTEGRATORS,
        help="the plant's integrator (default: the base's; rk4, the reference, or rosenbrock)",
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
    bar.add_quiet_flag(t)
    t.set_defaults(func=cmd_sweep_qr)
    t = sweeps.add_parser(
        "ssp4-r",
        help="ssp4: the LQR with R = I and with eq. 23's R over seeds (Gupta et al., section V)",
    )
    t.add_argument(
        "--scenario", help="an ssp4 scenario (an installed one's name or a file; default ssp4_lqr)"
    )
    t.add_argument("--seeds", type=int, default=20, help="seeds per R, from the scenario's (20)")
    t.add_argument("--json", action="store_true", help="machine-readable output")
    t.set_defaults(func=cmd_sweep_ssp4_r)
