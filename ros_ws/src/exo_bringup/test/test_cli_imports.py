"""``exo --help`` and every ``exo COMMAND --help`` import none of the heavy libraries.

The commands import NumPy, SciPy, Pinocchio, rclpy and the rest where they run, so that the
help of any command comes at the cost of Python's start and the parser (issue 15: under
0.5 s). Checked by the modules loaded, not by a clock: each help is asked in a fresh
interpreter, which then reports what it imported.
"""

from __future__ import annotations

import json
import subprocess
import sys

HEAVY = ("numpy", "scipy", "pinocchio", "rclpy", "matplotlib", "mcap", "numba", "pymoo")

PROBE = """
import argparse, json, sys
from exo_bringup.cli import build_parser

def helps(parser, path):
    yield path
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from helps(sub, [*path, name])

paths = list(helps(build_parser(), []))
argv = json.loads(sys.argv[1])
if argv is None:
    print(json.dumps(paths))
else:
    try:
        build_parser().parse_args([*argv, "--help"])
    except SystemExit:
        pass
    heavy = [m for m in json.loads(sys.argv[2]) if m in sys.modules]
    sys.stderr.write(json.dumps(heavy))
"""


def _run(argv: list[str] | None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", PROBE, json.dumps(argv), json.dumps(HEAVY)],
        capture_output=True,
        text=True,
        check=True,
    )


def test_no_help_imports_a_heavy_library() -> None:
    paths = json.loads(_run(None).stdout)
    assert ["tune", "impedance"] in paths and ["run"] in paths  # every command, nested too
    for path in paths:
        heavy = json.loads(_run(path).stderr)
        assert heavy == [], f"exo {' '.join(path)} --help imports {heavy}"
