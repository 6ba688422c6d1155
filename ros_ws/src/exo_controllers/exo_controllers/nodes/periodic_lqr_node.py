"""``ros2 run exo_controllers periodic_lqr``: the periodic LQR node (see ``controller_node``)."""

from __future__ import annotations

from exo_controllers.nodes.controller_node import run


def main(args: list[str] | None = None) -> None:
    """Spin the periodic_lqr controller."""
    run("periodic_lqr", args)


if __name__ == "__main__":
    main()
