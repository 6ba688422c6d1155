"""Control laws found by name: the project's own, and those other packages add.

A package outside this repository adds a controller by naming a ``LawSpec`` in a Python entry
point of the group ``exostack.laws``:

    SOFT_PD = LawSpec(SoftPdSettings, build)
    entry_points={"exostack.laws": ["soft_pd = my_package:SOFT_PD"]}

where ``SoftPdSettings`` is a frozen dataclass of the law's own parameters (default-constructible;
its docstring's ``Attributes`` describe them to ``ros2 param``) and ``build(config:
ControllerConfig) -> ControlLaw`` makes the law of a configuration: the model, the reference and
the control grid are the configuration's, as for the project's own laws, and
``config.settings`` is a ``SoftPdSettings``. An entry point may also name a bare builder: a law
with no parameters of its own (``NoSettings``). Once that package is installed, ``soft_pd`` is
a controller like the others: ``./exo run --controller soft_pd``, a ``soft_pd:`` section in a
scenario file, and the generic executable ``ros2 run exo_controllers controller --ros-args -r
__node:=soft_pd`` (the law is the node's name, and it declares the shared parameters and the
law's own). The project's own laws are registered in the same group (``setup.py``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import fields, is_dataclass
from typing import TYPE_CHECKING, NamedTuple

from exo_core.registry import Registry

if TYPE_CHECKING:
    from exo_controllers.config import ControllerConfig
    from exo_controllers.laws.base import ControlLaw

GROUP = "exostack.laws"
BUILTIN_LAWS = ("lqr", "pd", "fl_lqr", "pid", "ctc", "smc", "impedance", "periodic_lqr")


class LawSpec(NamedTuple):
    """A law as the registry knows it: its own parameter type and its builder.

    Attributes:
        settings: a frozen, default-constructible dataclass of the law's own parameters.
        build: the law of a configuration whose ``settings`` is a ``settings`` instance.
    """

    settings: type
    build: Callable[[ControllerConfig], ControlLaw]

    def keys(self) -> tuple[str, ...]:
        """The names of the law's own parameters."""
        return tuple(f.name for f in fields(self.settings))


def _builtin(name: str) -> LawSpec:
    from exo_controllers.builtin import BUILTIN_SPECS

    return BUILTIN_SPECS[name]


def _accept(target: object) -> LawSpec:
    """A ``LawSpec``, or a bare builder as a law without settings."""
    if isinstance(target, LawSpec):
        if not (isinstance(target.settings, type) and is_dataclass(target.settings)):
            raise ValueError("its settings are not a dataclass")
        return target
    if callable(target):
        from exo_controllers.settings import NoSettings

        return LawSpec(NoSettings, target)
    raise ValueError("it names neither a LawSpec nor a builder")


LAWS: Registry[LawSpec] = Registry(GROUP, "controller", BUILTIN_LAWS, _builtin, _accept)
law_names = LAWS.names
law_spec = LAWS.get
refresh = LAWS.refresh
