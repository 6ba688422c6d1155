"""Control laws found by name: the project's own, and those other packages add.

A package outside this repository adds a controller by naming a builder in a Python entry
point of the group ``exostack.laws``:

    entry_points={"exostack.laws": ["soft_pd = my_package:build"]}

where ``build(config: ControllerConfig) -> ControlLaw`` makes the law of a configuration (the
model, the reference and the control grid are the configuration's, as for the project's own
laws). Once that package is installed, ``soft_pd`` is a controller like the others: ``./exo run
--controller soft_pd``, a ``soft_pd:`` section in a scenario file, and the generic executable
``ros2 run exo_controllers controller --ros-args -r __node:=soft_pd`` (the law is the node's
name). The project's own laws are registered in the same group (``setup.py``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from importlib.metadata import EntryPoint, entry_points
from typing import TYPE_CHECKING

from exo_core.errors import ParameterError

if TYPE_CHECKING:
    from exo_controllers.config import ControllerConfig
    from exo_controllers.laws.base import ControlLaw

GROUP = "exostack.laws"
BUILTIN_LAWS = ("lqr", "pd", "fl_lqr", "pid", "ctc", "smc", "impedance", "periodic_lqr")


@functools.cache
def _entry_points() -> Mapping[str, EntryPoint]:
    return {ep.name: ep for ep in entry_points(group=GROUP)}


def refresh() -> None:
    """Look the entry points up again (after installing a package in this process)."""
    _entry_points.cache_clear()


def law_names() -> tuple[str, ...]:
    """Every law's name: the project's own in their usual order, then the others sorted."""
    others = sorted(n for n in _entry_points() if n not in BUILTIN_LAWS)
    return (*BUILTIN_LAWS, *others)


def law_builder(name: str) -> Callable[[ControllerConfig], ControlLaw]:
    """The builder an entry point names for ``name`` (refused by name when there is none)."""
    ep = _entry_points().get(name)
    if ep is None:
        raise ParameterError("controller", name, f"must be one of {', '.join(law_names())}")
    try:
        builder = ep.load()
    except (ImportError, AttributeError) as err:
        raise ParameterError(
            "controller", name, f"its entry point {ep.value} fails: {err}"
        ) from None
    if not callable(builder):
        raise ParameterError("controller", name, f"its entry point {ep.value} is not callable")
    return builder  # type: ignore[no-any-return]
