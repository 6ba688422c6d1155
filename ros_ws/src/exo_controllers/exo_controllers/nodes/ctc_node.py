"""``ros2 run exo_controllers ctc``: the ctc controller node (see ``controller_node``)."""

from __future__ import annotations

from exo_controllers.nodes.controller_node import run


def main(args: list[str] | None = None) -> None:
    """Spin the ctc controller."""
    run("ctc", args)


if __name__ == "__main__":
    main()
