"""``exo run``: the in-process ROS graph of a scenario, recorded, then scored from the bag alone."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from exo_bringup import progress as bar
from exo_bringup.commands import common


def cmd_run(args: argparse.Namespace) -> int:
    """The in-process ROS graph, recorded to a bag, then scored from the bag alone.

    Stopped early, it says so in one line, without scores: SIGINT or SIGTERM (status 130 or
    143; the bag is finished and holds every step run), or a recording that stopped (status 1;
    the bag is what its writer left).
    """
    common.ensure_local_dds()
    from exo_bringup.graph import RecordingError, RunInterrupted, SignalStop, run_scenario

    scenario = common.scenario_from_args(args)
    plant, controller = scenario.plant, scenario.controller
    bag = Path(args.bag or str(scenario.recorder.get("bag_path") or "") or common.DEMO_BAG)
    try:
        title = f"exo run {plant.model} {controller.controller}"
        with SignalStop() as stop, bar.progress(title, 1.0, bar.wanted(args)) as update:
            result = run_scenario(
                scenario,
                bag,
                stop=stop,
                progress=lambda k, n: update(k / max(n, 1), f"step {k}/{n}"),
            )
    except RunInterrupted as stopped:
        print(f"exo run: {stopped}", file=sys.stderr)
        return stopped.status
    except RecordingError as failed:
        print(f"exo run: {failed}", file=sys.stderr)
        return 1
    extra: dict[str, object] = {
        "bag": str(bag),
        "model": plant.model,
        "controller": controller.controller,
        "seed": plant.seed,
        # Control periods integrated; the table's "steps: N total" counts the states (N + 1).
        "control_periods": result.steps,
    }
    status = common.report_bag(bag, args, extra, controller)
    if result.verdict is not None:
        print(f"exo run: {result.verdict}", file=sys.stderr)
        return status or 3
    return status


def add_parser(sub: Any) -> None:
    """Register ``run`` on the ``exo`` subparsers ``sub``."""
    p = sub.add_parser("run", help="run the in-process ROS graph and record a bag")
    common.add_scenario_flags(p)
    p.add_argument(
        "--bag",
        help="output bag: a .mcap file, any other path a rosbag2 folder (DIR/metadata.yaml, "
        f"DIR/DIR_0.mcap; default: the scenario's recorder bag_path, else {common.DEMO_BAG})",
    )
    p.add_argument(
        "--rate", type=float, help="real-time factor; 0 = as fast as possible (the default)"
    )
    common.add_prosthesis_output(p)
    bar.add_quiet_flag(p)
    p.set_defaults(func=cmd_run)
