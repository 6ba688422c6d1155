"""``exo``: run, simulate, score, replay and benchmark exostack scenarios; plot and repair bags.

Each command is a module of ``exo_bringup.commands``. A run is a scenario
(``exo_bringup.scenario``): defaults < the model's policy < ``--scenario NAME|FILE`` (a ROS 2
parameter file, one section per node) < flags. Errors a user can act on print one line and
exit non-zero, without a traceback: 1 a file that cannot be made, read or written (and a
recording that stopped), 2 refused input, 3 a run that failed, 4 scores that cannot be
computed, 130 and 143 SIGINT and SIGTERM (docs/tools.md).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from types import ModuleType
from typing import NoReturn

from exo_core.errors import ExoError
from exo_core.numerics import pin_numpy_dispatch


def commands() -> tuple[ModuleType, ...]:
    """The command modules, in ``exo --help``'s order.

    Imported when the parser is built, inside ``main``'s guard: they import NumPy, SciPy and
    the models (a second or two), and a Ctrl-C meanwhile is one line too, not a traceback.
    """
    from exo_bringup.commands import (
        bag,
        bench,
        compare,
        gait,
        plot,
        replay,
        run,
        score,
        sim,
        sweep,
        tune,
    )

    return (run, sim, score, plot, replay, bag, compare, tune, gait, sweep, bench)


class OneLineParser(argparse.ArgumentParser):
    """argparse, with a refused command line said in one line (status 2), not the usage block.

    The house rule for refused input; ``--help`` still prints the whole usage. Sub-commands'
    parsers are of this class too (argparse makes them of their parent's).
    """

    def error(self, message: str) -> NoReturn:
        """One line: the command, what was wrong, where the options are."""
        self.exit(2, f"{self.prog}: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The ``exo`` argument parser: each command module adds its own."""
    parser = OneLineParser(prog="exo", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for command in commands():
        command.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    pin_numpy_dispatch()  # before any command imports NumPy (exo_core.numerics)
    try:
        args = build_parser().parse_args(argv)
    except KeyboardInterrupt:  # Ctrl-C while the commands are being imported
        print("exo: interrupted (SIGINT)", file=sys.stderr)
        return 130
    try:
        return int(args.func(args))
    except ExoError as err:
        print(f"exo {args.command}: {err}", file=sys.stderr)
        return err.exit_status
    except KeyboardInterrupt:  # Ctrl-C (exo run stops its graph itself, saying where)
        print(f"exo {args.command}: interrupted (SIGINT)", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head` and the like
        sys.stderr.close()
        return 0
    except OSError as err:  # a path that cannot be made, read or written: a full disk, ...
        where = f" {err.filename}" if err.filename else ""
        print(f"exo {args.command}: cannot use{where}: {err.strerror or err}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
