"""``exo bag``: work on recorded bags (``exo bag repair IN [OUT]``: a cut-off one, finished)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from exo_core.errors import ExoError


def cmd_repair(args: argparse.Namespace) -> int:
    """Rewrite a truncated or footerless bag as a finished one; say what was kept, in one line.

    Status 0 once written; 2 when refused (not a bag, nothing to recover, OUT = IN); 1 when OUT
    cannot be made or written (a full disk); one line saying why.
    """
    from exo_bag.repair import repair_bag

    try:
        report = repair_bag(Path(args.bag), Path(args.out) if args.out else None)
    except ExoError as err:
        print(f"exo bag repair: {err}", file=sys.stderr)
        return err.exit_status
    print(f"exo bag repair: {report.summary()}")
    return 0


def add_parser(sub: Any) -> None:
    """Register ``bag`` and its subcommands on the ``exo`` subparsers ``sub``."""
    p = sub.add_parser("bag", help="work on recorded bags (repair)")
    bag_sub = p.add_subparsers(dest="bag_command", required=True, metavar="SUBCOMMAND")
    r = bag_sub.add_parser(
        "repair",
        help="rewrite a cut-off bag (a killed recorder) as a finished one",
        description="Rewrite a truncated or footerless bag as a finished one (summary, index, "
        "footer; the same schemas, channels and metadata), keeping every complete message up "
        "to the damage, and say in one line what was kept per topic and where the damage was. "
        "The repaired bag records that it was cut (exo score notes it).",
    )
    r.add_argument("bag", help="the damaged bag (only read)")
    r.add_argument(
        "out", nargs="?", help="the finished bag to write (default: BAG with .repaired.mcap)"
    )
    r.set_defaults(func=cmd_repair)
