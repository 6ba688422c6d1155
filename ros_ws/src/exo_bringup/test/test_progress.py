"""Progress bars: on a terminal only, off with --quiet, with the job's own figures."""

from __future__ import annotations

import argparse
import io

from exo_bringup.progress import add_quiet_flag, progress, wanted


class Terminal(io.StringIO):
    """A stream that says it is a terminal."""

    def isatty(self) -> bool:
        return True


def _args(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_quiet_flag(parser)
    parser.add_argument("--json", action="store_true")
    return parser.parse_args(list(argv))


def test_shown_on_a_terminal_only_and_never_with_quiet() -> None:
    assert wanted(_args(), Terminal())
    assert wanted(_args("--json"), Terminal())  # the result goes to stdout, the bar to stderr
    assert not wanted(_args(), io.StringIO())  # a log file, a pipe, CI
    assert not wanted(_args("--quiet"), Terminal())


def test_the_bar_shows_the_position_the_elapsed_time_and_the_jobs_text() -> None:
    out = Terminal()
    with progress("tune", 4, True, out) as update:
        for gen in range(1, 5):
            update(gen, f"gen {gen}/4")
    text = out.getvalue()
    assert "tune" in text and "gen 4/4" in text and "100%" in text
    assert " in " in text and "eta" in text  # elapsed, and the estimate while it ran


def test_disabled_it_writes_nothing() -> None:
    out = Terminal()
    with progress("tune", 4, False, out) as update:
        update(2, "gen 2/4")
    assert out.getvalue() == ""
