"""Models found by name: the project's own, and those other packages add.

A package outside this repository adds a model by naming a ``ModelSpec`` in a Python entry
point of the group ``exostack.models``:

    HEAVY = ModelSpec(build, reference, ModelPolicy("lqr"), skeleton)
    entry_points={"exostack.models": ["ssp4_heavy = my_package:HEAVY"]}

where ``build(mass_scale, subject)`` makes the ``Model`` (``subject`` is ``(height_m, mass_kg)``
or None; the model's ``name`` is the registered name), ``reference(model, phases,
amplitudes_deg, period_s, gait)`` makes its reference trajectory, the policy says how the model
runs unless a scenario says otherwise (``exo_plant.policy``), and ``skeleton(model)``, if given,
what the plant draws of it on ``/skeleton`` (``exo_plant.skeleton``; a model without one is not
drawn). Once that package is installed, the model is a model like the others: ``model:
ssp4_heavy`` in a scenario, ``./exo sim --model ssp4_heavy``, ``-p model:=ssp4_heavy`` of the
plant and the controllers. The project's own models are registered in the same group
(``setup.py``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, NamedTuple

from exo_core.registry import Registry

if TYPE_CHECKING:
    from exo_plant.models.base import Model
    from exo_plant.policy import ModelPolicy
    from exo_plant.references.base import Reference
    from exo_plant.skeleton import Skeleton

GROUP = "exostack.models"
BUILTIN_MODELS = ("ssp4", "leg7", "walker9", "prosthesis3")


class ModelSpec(NamedTuple):
    """A model as the registry knows it.

    Attributes:
        build: ``(mass_scale, subject or None) -> Model``, every segment mass scaled.
        reference: ``(model, phases, amplitudes_deg, period_s, gait) -> Reference``; empty / 0
            shape arguments mean the model's default.
        policy: the defaults a scenario of this model starts from.
        skeleton: ``(model) -> Skeleton``, the model's geometry in the world frame, which the
            plant publishes on ``/skeleton``; None: the model is not drawn.
    """

    build: Callable[[float, tuple[float, float] | None], Model]
    reference: Callable[[Model, int, Sequence[float], float, str], Reference]
    policy: ModelPolicy
    skeleton: Callable[[Model], Skeleton] | None = None


def _builtin(name: str) -> ModelSpec:
    from exo_plant.builtin import BUILTIN_SPECS

    return BUILTIN_SPECS[name]


def _accept(target: object) -> ModelSpec:
    if not isinstance(target, ModelSpec):
        raise ValueError("it names no ModelSpec")
    return target


MODELS: Registry[ModelSpec] = Registry(GROUP, "model", BUILTIN_MODELS, _builtin, _accept)
model_names = MODELS.names
model_spec = MODELS.get
check_model = MODELS.check
refresh = MODELS.refresh
