"""Parameter files as YAML: read the way ROS reads them, refused in one line when they cannot be.

Two differences from ``yaml.safe_load`` matter for parameter files:

- **Numbers.** PyYAML follows YAML 1.1, whose floats need a dot: ``1e300`` and ``2E-3`` are
  strings there. rcl's parameter-file parser (``rcl_yaml_param_parser``), which reads the same
  file when the nodes start from it, takes them as doubles (it tries an integer, then ``strtod``).
  ``load`` reads them as floats too, so a scenario means one thing to ``exo`` and to the nodes.
- **Depth.** PyYAML composes recursively: a document nested some thousands deep raises
  ``RecursionError``. No parameter file nests deeper than a few levels; ``load`` refuses one
  nested past ``MAX_DEPTH`` before composing it, and turns any other failure into a
  ``ScenarioError`` naming the file and the line.
"""

from __future__ import annotations

import re
from functools import cache
from typing import Any

from exo_core.errors import ScenarioError

MAX_DEPTH = 64
"""Deepest nesting of flow or block collections accepted (parameter files use 3 or 4)."""

# YAML 1.2's exponent floats without a dot (1e300, -2E-3, 1_000e3), which YAML 1.1 leaves as
# strings; floats with a dot are resolved by PyYAML's own rule already.
_EXPONENT_FLOAT = re.compile(r"^[-+]?[0-9][0-9_]*[eE][-+]?[0-9]+$")


@cache
def _loader() -> type:
    import yaml

    class Loader(yaml.SafeLoader):  # type: ignore[misc]  # yaml has no type hints here
        """``SafeLoader`` that also resolves exponent floats without a dot."""

    Loader.add_implicit_resolver("tag:yaml.org,2002:float", _EXPONENT_FLOAT, list("-+0123456789"))
    return Loader


def load(text: str, where: str) -> Any:
    """The YAML document ``text`` (from ``where``, named in a refusal), or ``ScenarioError``."""
    import yaml

    try:
        _check_depth(text, where)
        loader = _loader()(text)
        try:
            return loader.get_single_data()
        finally:
            loader.dispose()
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        at = f" at line {mark.line + 1}" if mark is not None else ""
        raise ScenarioError(f"{where}: not valid YAML{at}") from None


def _check_depth(text: str, where: str) -> None:
    """Refuse ``text`` nested past ``MAX_DEPTH``, from its event stream (which is flat)."""
    import yaml

    depth = 0
    for event in yaml.parse(text, Loader=_loader()):
        if isinstance(event, yaml.CollectionStartEvent):
            depth += 1
            if depth > MAX_DEPTH:
                line = event.start_mark.line + 1
                raise ScenarioError(
                    f"{where}: nested deeper than {MAX_DEPTH} levels at line {line}"
                )
        elif isinstance(event, yaml.CollectionEndEvent):
            depth -= 1
