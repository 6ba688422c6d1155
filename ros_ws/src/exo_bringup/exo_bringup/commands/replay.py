"""``exo replay``: a bag's messages published on their topics in recorded order."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from exo_bringup.commands import common
from exo_core.errors import ScenarioError


def cmd_replay(args: argparse.Namespace) -> int:
    """Publish a bag's messages on their topics in recorded order."""
    common.ensure_local_dds()
    from exo_bag.nodes.replay_node import replay_bag

    if args.topics:
        from exo_bag.reader import topic_counts

        missing = sorted(set(args.topics) - set(topic_counts(Path(args.bag))))
        if missing:
            raise ScenarioError(
                f"{', '.join(missing)}: not in {args.bag} "
                f"(it has {', '.join(sorted(topic_counts(Path(args.bag))))})"
            )
    counts = replay_bag(Path(args.bag), rate=args.rate, topics=args.topics)
    if args.json:
        print(json.dumps({"bag": args.bag, "published": counts}, indent=2))
    else:
        for topic, n in sorted(counts.items()):
            print(f"{topic}: {n} messages")
    return 0


def add_parser(sub: Any) -> None:
    """Register ``replay`` on the ``exo`` subparsers ``sub``."""
    p = sub.add_parser("replay", help="publish a bag's messages on their topics")
    p.add_argument("bag")
    p.add_argument("--rate", type=float, default=0.0, help="playback rate; 0 = as fast as possible")
    p.add_argument("--topics", nargs="+", help="only these topics")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=cmd_replay)
