"""``exo bench``: real-time factors and the per-step cost split."""

from __future__ import annotations

import argparse
import json
from typing import Any

from exo_bringup.commands import common


def cmd_bench(args: argparse.Namespace) -> int:
    """Real-time factors and the per-step cost split."""
    common.ensure_local_dds()
    from exo_bringup.bench import run_bench

    scenario = common.scenario_from_args(args)
    plant, controller = scenario.plant, scenario.controller
    report = run_bench(plant, controller, repeats=args.repeats)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        for key, value in report.items():
            print(f"{key:<40} {value}")
    return 0


def add_parser(sub: Any) -> None:
    """Register ``bench`` on the ``exo`` subparsers ``sub``."""
    p = sub.add_parser("bench", help="real-time factors and per-step costs")
    common.add_scenario_flags(p)
    p.add_argument("--repeats", type=int, default=3, help="runs per measurement (best is kept)")
    p.set_defaults(func=cmd_bench)
