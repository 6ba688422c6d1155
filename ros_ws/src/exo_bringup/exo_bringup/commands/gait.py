"""``exo gait optimize``: walker9's optimal periodic gait by direct collocation."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from exo_bringup import progress as bar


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
    title = f"gait optimize (at most {args.max_iter} iterations)"
    with bar.progress(title, args.max_iter, bar.wanted(args)) as update:
        result = optimize_gait(settings, progress=lambda it: update(it, f"iteration {it}"))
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


def add_parser(sub: Any) -> None:
    """Register ``gait`` on the ``exo`` subparsers ``sub``."""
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
    bar.add_quiet_flag(t)
    t.set_defaults(func=cmd_gait_optimize)
