"""The one entry-point pattern every exostack executable uses (ros2/examples' Jazzy idiom)."""

from __future__ import annotations

import sys
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation
from rclpy.node import Node

from exo_core.errors import ExoError


def init_or_exit(label: str, args: list[str] | None, **kwargs: object) -> None:
    """``rclpy.init``; a malformed command line or params file is one line and status 2.

    rcl refuses, for instance, a list mixing integers and doubles (``Q: [1.0, 2]``) or an
    override without a value (``-p Q:=``); its own log line comes before this one.
    """
    try:
        rclpy.init(args=args, **kwargs)  # type: ignore[arg-type]
    except rclpy_implementation.RCLError as err:
        reason = str(err).splitlines()[0].split(", at /")[0]  # without rcl's source locations
        print(f"{label}: {reason}", file=sys.stderr)
        raise SystemExit(2) from None


def run_node[N: Node](
    label: str,
    make: Callable[[], N],
    args: list[str] | None = None,
    prepare: Callable[[N], None] | None = None,
    errors: tuple[type[Exception], ...] = (ExoError,),
) -> None:
    """``rclpy.init``, build the node, spin it, and shut down cleanly.

    A malformed command line (``init_or_exit``) or a construction error of the kinds in
    ``errors`` (bad parameters) prints one line naming the executable and exits with status 2,
    without a traceback. ``prepare`` runs once the node
    exists (for example to make it shut down by itself when done).
    """
    init_or_exit(label, args)
    try:
        node = make()
    except errors as err:
        print(f"{label}: {err}", file=sys.stderr)
        rclpy.try_shutdown()
        raise SystemExit(2) from None
    if prepare is not None:
        prepare(node)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
