"""``ros2 run exo_controllers pid``: the pid controller node (see ``controller_node``)."""

from __future__ import annotations

from exo_controllers.nodes.controller_node import run


def main(args: list[str] | None = None) -> None:
    """Spin the pid controller."""
    run("pid", args)


if __name__ == "__main__":
    main()
