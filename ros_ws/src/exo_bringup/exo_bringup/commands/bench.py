"""``exo bench``: real-time factors and the per-step cost split."""

from __future__ import annotations

import argparse
import json
from typing import Any

from exo_bringup.commands import common
from exo_core.errors import ScenarioError


def cmd_bench(args: argparse.Namespace) -> int:
    """Real-time factors and the per-step cost split."""
    common.ensure_local_dds()
    from exo_bringup.bench import run_bench

    scenario = common.scenario_from_args(args)
    plant, controller = scenario.plant, scenario.controller
    if args.mujoco and plant.model != "walker9":
        raise ScenarioError(f"--mujoco times walker9's segments in MuJoCo, not {plant.model}")
    if args.mujoco:
        from exo_bringup.bench_mujoco import require_mujoco

        require_mujoco()  # before the minute the rest takes
    report = run_bench(plant, controller, repeats=args.repeats, mujoco=args.mujoco)
    if args.json:  # stable snake_case keys, units in the names (exo_bringup.bench.Figure)
        print(json.dumps({f.key: f.value for f in report}, indent=2))
    else:
        width = max(len(f.label) for f in report)
        for f in report:
            value = "n/a (no such engine for this scenario)" if f.value is None else f.value
            print(f"{f.label:<{width}}  {value}")
    return 0


def add_parser(sub: Any) -> None:
    """Register ``bench`` on the ``exo`` subparsers ``sub``."""
    p = sub.add_parser(
        "bench",
        help="real-time factors and per-step costs (--json: stable keys with units, for machines)",
    )
    common.add_scenario_flags(p)
    p.add_argument("--repeats", type=int, default=3, help="runs per measurement (best is kept)")
    p.add_argument(
        "--mujoco",
        action="store_true",
        help="walker9: also time its segments in MuJoCo (1 ms, implicitfast) in the same run; "
        "mujoco is not a dependency: PYTHONPATH=DIR with DIR from pip install --target DIR mujoco",
    )
    p.set_defaults(func=cmd_bench)
