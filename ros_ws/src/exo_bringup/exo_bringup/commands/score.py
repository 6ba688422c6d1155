"""``exo score``: the scores of a recorded bag, from its contents alone."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from exo_bringup.commands import common


def cmd_score(args: argparse.Namespace) -> int:
    """Score a bag from its contents alone."""
    return common.report_bag(Path(args.bag), args, {"bag": args.bag})


def add_parser(sub: Any) -> None:
    """Register ``score`` on the ``exo`` subparsers ``sub``."""
    p = sub.add_parser("score", help="score a recorded bag")
    p.add_argument("bag")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    common.add_prosthesis_output(p)
    p.set_defaults(func=cmd_score)
