"""``ros2 run exo_controllers lqr``: the lqr controller node (see ``controller_node``)."""

from __future__ import annotations

from exo_controllers.nodes.controller_node import run


def main(args: list[str] | None = None) -> None:
    """Spin the lqr controller."""
    run("lqr", args)


if __name__ == "__main__":
    main()
