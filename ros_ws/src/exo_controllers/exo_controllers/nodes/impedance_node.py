"""``ros2 run exo_controllers impedance``: the impedance controller (see ``controller_node``)."""

from __future__ import annotations

from exo_controllers.nodes.controller_node import run


def main(args: list[str] | None = None) -> None:
    """Spin the impedance controller."""
    run("impedance", args)


if __name__ == "__main__":
    main()
