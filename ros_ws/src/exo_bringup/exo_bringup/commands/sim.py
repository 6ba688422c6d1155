"""``exo sim``: a scenario headless, no ROS (the same cores, the same trajectory)."""

from __future__ import annotations

import argparse
import sys
from functools import partial
from typing import Any

from exo_bringup.commands import common
from exo_core.errors import ExoError


def cmd_sim(args: argparse.Namespace) -> int:
    """Headless run (no ROS): the same cores in a plain loop."""
    from exo_core.records import run_data_from_trajectory
    from exo_plant.perturbation import schedule
    from exo_plant.plant_core import PlantCore, run_verdict
    from exo_sim.engine import Run, engine_for

    scenario = common.scenario_from_args(args)
    plant, controller, pert = scenario.plant, scenario.controller, scenario.perturbation
    common.warn_impedance(controller)
    core = PlantCore(plant)
    if (note := core.past_reference) is not None:
        print(f"exo sim: {note}", file=sys.stderr)
    duration = core.n_steps * plant.control_period_s
    # exact: the headless run promises the graph's numbers (parity), bit for bit.
    run = Run(plant, controller, tuple(schedule(pert, duration)))
    (traj,) = engine_for([run], exact=True).run([run])
    extra: dict[str, object] = {
        "model": plant.model,
        "controller": controller.controller,
        "seed": plant.seed,
    }
    prosthesis = None
    if traj.prosthesis is not None:
        from exo_scoring.prosthesis import series_from_trajectory

        grf = (traj.t_ns * 1e-9, traj.prosthesis.grf_z_n)
        prosthesis = partial(
            common.prosthesis_report, series_from_trajectory(traj), args, None, grf
        )
    # The plant node's verdict on the same counts (a diverged model, too many unanswered steps).
    verdict = run_verdict(traj.stats, scenario.plant_options.max_unanswered_share, traj.diverged_ns)
    if verdict is None:
        return common.report(run_data_from_trajectory(traj), args, extra, controller, prosthesis)
    print(f"exo sim: {verdict}", file=sys.stderr)
    try:
        common.report(run_data_from_trajectory(traj), args, extra, controller, prosthesis)
    except ExoError as err:  # too little of the run to score
        print(f"exo sim: no scores: {err}", file=sys.stderr)
    return 3


def add_parser(sub: Any) -> None:
    """Register ``sim`` on the ``exo`` subparsers ``sub``."""
    p = sub.add_parser("sim", help="headless run, no ROS (same cores, same trajectory)")
    common.add_scenario_flags(p)
    common.add_prosthesis_output(p)
    p.set_defaults(func=cmd_sim)
