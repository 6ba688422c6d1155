"""Progress of a long job on stderr: a bar with the elapsed time and an estimate of the rest.

``exo tune``, ``exo sweep``, ``exo gait optimize`` and ``exo run`` show one while they work,
drawn by ``alive-progress`` (already installed: pymoo depends on it), on stderr so that stdout
stays the job's result (``--json``). It is off with ``--quiet`` and whenever stderr is not a
terminal (a log file, CI, a pipe), where a redrawn line is noise: the job's summary is printed
either way (with ``--json`` too).

The estimate is alive-progress's, from the rate so far; a job whose length is only bounded
(an optimizer's iteration limit) says so in its title.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TextIO

Update = Callable[[float, str], None]
"""``update(done, text)``: the job's position (out of its total) and a line of its figures."""


def add_quiet_flag(parser: argparse.ArgumentParser) -> None:
    """``--quiet``: no progress bar (a job's own output is unchanged)."""
    parser.add_argument(
        "--quiet", action="store_true", help="no progress bar on stderr (none off a terminal)"
    )


def wanted(args: argparse.Namespace, stream: TextIO | None = None) -> bool:
    """Whether to show progress: not ``--quiet``, and stderr is a terminal.

    ``--json`` keeps the bar: the result goes to stdout, the bar to stderr.
    """
    stream = sys.stderr if stream is None else stream
    quiet = bool(getattr(args, "quiet", False))
    isatty = getattr(stream, "isatty", None)
    return not quiet and callable(isatty) and bool(isatty())


@contextmanager
def progress(
    title: str, total: float, enabled: bool, stream: TextIO | None = None
) -> Iterator[Update]:
    """A progress bar of ``total`` units while the block runs; yields its ``update``.

    Disabled, ``update`` does nothing, so a job calls it the same way either way. The bar
    redraws itself a few times a second from alive-progress's thread; ``update`` only sets
    the position and the text.
    """
    if not enabled or total <= 0:
        yield _nothing
        return
    from alive_progress import alive_bar

    options: dict[str, Any] = {
        "title": title,
        "manual": True,
        "file": sys.stderr if stream is None else stream,
        "force_tty": True,
        "enrich_print": False,
        "refresh_secs": 0.2,
        "length": 24,
        "dual_line": True,  # the job's figures on a line of their own, not cut to fit
        "stats": "(eta {eta})",
        "stats_end": False,
        "receipt_text": True,  # the last figures stay on screen
    }
    with alive_bar(**options) as bar:

        def update(done: float, text: str = "") -> None:
            bar(min(max(done / total, 0.0), 1.0))
            if text:
                bar.text(text)

        yield update


def _nothing(done: float, text: str = "") -> None:
    """``update`` of a disabled bar."""
