"""The one entry-point pattern every exostack executable uses (ros2/examples' Jazzy idiom)."""

from __future__ import annotations

import sys
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from exo_plant.errors import ExoPlantError


def run_node[N: Node](
    label: str,
    make: Callable[[], N],
    args: list[str] | None = None,
    prepare: Callable[[N], None] | None = None,
    errors: tuple[type[Exception], ...] = (ExoPlantError,),
) -> None:
    """``rclpy.init``, build the node, spin it, and shut down cleanly.

    A construction error of the kinds in ``errors`` (bad parameters) prints one line naming the
    executable and exits with status 2, without a traceback. ``prepare`` runs once the node
    exists (for example to make it shut down by itself when done).
    """
    rclpy.init(args=args)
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
