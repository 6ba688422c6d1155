"""``ros2 run exo_controllers fl_lqr``: the fl_lqr controller node (see ``controller_node``)."""

from __future__ import annotations

from exo_controllers.nodes.controller_node import run


def main(args: list[str] | None = None) -> None:
    """Spin the fl_lqr controller."""
    run("fl_lqr", args)


if __name__ == "__main__":
    main()
