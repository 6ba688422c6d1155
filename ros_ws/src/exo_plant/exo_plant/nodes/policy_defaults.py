"""The model's policy as the defaults of a node's parameter declarations."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping

from rclpy.node import Node

from exo_plant.policy import ModelPolicy, model_policy


class PolicyDefaults(Mapping[str, object]):
    """The model's policy (``exo_plant.policy``) as the defaults of a node's declarations.

    ``declare_config`` looks a field's default up just before declaring it, so this mapping
    works the defaults out from the parameters already declared: ``model`` (the first field),
    and ``duration_s`` when it is declared before the fields that depend on it (the plant's
    ``phases``), else the ``duration_s`` given here (a controller's node option). A node
    started from a scenario file thus gets the model's defaults under the file and ``-p``, as
    the scenario loader gives them (``exo_bringup.scenario``).
    """

    def __init__(
        self,
        node: Node,
        which: Callable[[ModelPolicy, float], Mapping[str, object]],
        duration_s: float | None = None,
    ) -> None:
        self._node = node
        self._which = which
        self._duration_s = duration_s

    def _resolved(self) -> Mapping[str, object]:
        if not self._node.has_parameter("model"):
            return {}  # ``model`` itself: the dataclass's default
        policy = model_policy(str(self._node.get_parameter("model").value))
        duration = self._duration_s
        if duration is None:
            declared = self._node.has_parameter("duration_s")
            duration = float(self._node.get_parameter("duration_s").value) if declared else 0.0
        return self._which(policy, duration)

    def __getitem__(self, key: str) -> object:
        return self._resolved()[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._resolved())

    def __len__(self) -> int:
        return len(self._resolved())
