"""``exo compare``: several controllers on one scenario, one bag each, Table 5 layout."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from exo_bringup.commands import common
from exo_controllers.registry import law_names
from exo_tuner.errors import ExoTunerError


def cmd_compare(args: argparse.Namespace) -> int:
    """Every listed controller on the same scenario, one bag each, Table 5 layout."""
    common.ensure_local_dds()
    from exo_bringup.compare import compare, format_table5, plot

    spec = args.controllers
    if spec is None:  # the scenario's controller sections, else Table 5's four
        source = args.scenario or args.params
        from exo_bringup.scenario import controller_names_in, find_scenario, read_sections

        present = controller_names_in(read_sections(find_scenario(source))) if source else []
        spec = ",".join(present) or "fl_lqr,pid,ctc,smc"
    names = [n.strip() for n in spec.split(",") if n.strip()]
    unknown = [n for n in names if n not in law_names()]
    if not names or unknown:
        raise ExoTunerError(f"--controllers {spec!r}: choose from {', '.join(law_names())}")
    # The paper's comparison starts on the trajectory with perfect sensors: so do we, unless
    # the scenario or the flags say otherwise.
    if not (args.scenario or args.params):
        args.offset_std = 0.0 if args.offset_std is None else args.offset_std
        args.noise_std = 0.0 if args.noise_std is None else args.noise_std
        if args.model == "leg7" and args.gait is None:  # the paper's load (Table 5's peaks)
            args.gait = "paper_load"
    scenarios = []
    for name in names:
        args.controller = name
        scenarios.append(common.scenario_from_args(args))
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


def add_parser(sub: Any) -> None:
    """Register ``compare`` on the ``exo`` subparsers ``sub``."""
    p = sub.add_parser("compare", help="several controllers on one scenario (Table 5 layout)")
    common.add_scenario_flags(p)
    p.add_argument(
        "--controllers",
        help="comma-separated controllers (default: the scenario's controller sections, else "
        "fl_lqr,pid,ctc,smc)",
    )
    p.add_argument("--bag-dir", default="bags/compare", help="where the bags go")
    p.add_argument("--plot", help="PNG of tracking error and torque per joint and controller")
    p.set_defaults(func=cmd_compare)
