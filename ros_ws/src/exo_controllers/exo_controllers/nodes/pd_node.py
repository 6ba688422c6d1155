"""``ros2 run exo_controllers pd``: the pd controller node (see ``controller_node``)."""

from __future__ import annotations

from exo_controllers.nodes.controller_node import run


def main(args: list[str] | None = None) -> None:
    """Spin the pd controller."""
    run("pd", args)


if __name__ == "__main__":
    main()
