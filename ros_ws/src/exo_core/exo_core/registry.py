"""Things found by name through Python entry points: the project's own first, then others'.

One registry per kind (laws: ``exo_controllers.registry``; models: ``exo_plant.registry``). The
project's own are looked up directly (they are registered in the same group by their
``setup.py``, as another package's are); another package's are loaded from its entry point,
checked by ``accept``, and refused by name when they fail.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from importlib.metadata import EntryPoint, entry_points

from exo_core.errors import ParameterError


@functools.cache
def _exostack_points() -> Mapping[str, tuple[EntryPoint, ...]]:
    """Every entry point of an ``exostack.*`` group, by group, from one scan.

    Finding entry points reads every installed distribution's metadata (about 0.1 s with the
    ROS wheels here), whatever the group: the laws' and the models' registries share one scan,
    so that ``exo --help``, which lists both, pays it once.
    """
    found: dict[str, list[EntryPoint]] = {}
    for ep in entry_points():
        if ep.group.startswith("exostack."):
            found.setdefault(ep.group, []).append(ep)
    return {group: tuple(eps) for group, eps in found.items()}


class Registry[T]:
    """Names to ``T`` through the entry-point group ``group``.

    Args:
        group: the entry-point group (``exostack.laws``).
        parameter: the parameter a name is the value of, for refusals (``controller``).
        builtin: the project's own names, in their usual order.
        load_builtin: the project's own ``T`` of a name.
        accept: an entry point's loaded object as a ``T``; a ``ValueError`` says why it is not
            one.
    """

    def __init__(
        self,
        group: str,
        parameter: str,
        builtin: tuple[str, ...],
        load_builtin: Callable[[str], T],
        accept: Callable[[object], T],
    ) -> None:
        self.group = group
        self._parameter = parameter
        self.builtin = builtin
        self._load_builtin = load_builtin
        self._accept = accept
        self._entry_points: Mapping[str, EntryPoint] | None = None
        self.get = functools.cache(self._get)

    def _points(self) -> Mapping[str, EntryPoint]:
        if self._entry_points is None:
            self._entry_points = {ep.name: ep for ep in _exostack_points().get(self.group, ())}
        return self._entry_points

    def refresh(self) -> None:
        """Look the entry points up again (after installing a package in this process)."""
        _exostack_points.cache_clear()
        self._entry_points = None
        self.get.cache_clear()

    def names(self) -> tuple[str, ...]:
        """Every name: the project's own in their usual order, then the others sorted."""
        others = sorted(n for n in self._points() if n not in self.builtin)
        return (*self.builtin, *others)

    def unknown(self, name: str) -> ParameterError:
        """The refusal of a name that is not registered, listing those that are."""
        return ParameterError(self._parameter, name, f"must be one of {', '.join(self.names())}")

    def check(self, name: str) -> None:
        """Refuse an unknown name (without loading anything)."""
        if name not in self.builtin and name not in self._points():
            raise self.unknown(name)

    def _get(self, name: str) -> T:
        if name in self.builtin:
            return self._load_builtin(name)
        ep = self._points().get(name)
        if ep is None:
            raise self.unknown(name)
        try:
            return self._accept(ep.load())
        except (ImportError, AttributeError, ValueError) as err:
            raise ParameterError(
                self._parameter, name, f"its entry point {ep.value} fails: {err}"
            ) from None
