"""``exo plot``: the figures of a recorded bag (tracking, torques, power, energy or capacitor).

The drawing is ``exo_scoring.bag_figures``'s; this command names the files it wrote, one a line,
and each figure it could not draw with the topic the bag lacks. Status 0 when at least one
figure was written, 2 when none could be (one more line says why).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any


def cmd_plot(args: argparse.Namespace) -> int:
    """Draw the bag's figures into ``--out`` (default: beside the bag, ``BAG_plots/``)."""
    from exo_scoring.bag_figures import plot_bag

    bag = Path(args.bag)
    out = Path(args.out) if args.out else bag.with_name(f"{bag.stem}_plots")
    outcomes = plot_bag(bag, out, animate=args.animate)
    written = [o for o in outcomes if o.path is not None]
    for outcome in outcomes:
        print(f"exo plot: {outcome.line}", file=sys.stdout if outcome.path else sys.stderr)
    if not written:
        print(f"exo plot: no figure could be drawn from {bag}", file=sys.stderr)
        return 2
    return 0


def add_parser(sub: Any) -> None:
    """Register ``plot`` on the ``exo`` subparsers ``sub``."""
    p = sub.add_parser(
        "plot",
        help="PNG figures of a recorded bag (tracking, torques, power, energy, capacitor)",
        description="Write the figures of a recorded bag as PNG files, each titled with the "
        "run's model, controller, seed and duration, the fall marked where the model fell: "
        "tracking per coordinate (/reference), efforts, power, absolute work, and prosthesis3's "
        "capacitor (/capacitor). A figure whose topic the bag lacks is named, with the topic, "
        "and the others are written. Status 0 when one or more were written, else 2.",
    )
    p.add_argument("bag", help="the recorded .mcap")
    p.add_argument("--out", help="the folder to write into (default: BAG's name + _plots)")
    p.add_argument(
        "--animate",
        action="store_true",
        help="also write skeleton.gif, the skeleton (/skeleton) seen from the side in sim time",
    )
    p.set_defaults(func=cmd_plot)
