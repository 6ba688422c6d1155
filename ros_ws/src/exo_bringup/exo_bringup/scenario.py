"""The scenario: one typed, validated description of a run, read the way the nodes read it.

A scenario is a ROS 2 parameter file, one section per node, exactly as ``ros2 run ...
--ros-args --params-file FILE`` gives it to each node:

    /**:                      # every node that declares the key takes it
      ros__parameters: {model: walker9, duration_s: 11.396, seed: 3}
    plant:
      ros__parameters: {command_timeout_s: 5.0}
    periodic_lqr:             # the controller node, named after its law
      ros__parameters: {qr_ratio: 10.0}
    perturbation:
      ros__parameters: {kind: type1}
    recorder:
      ros__parameters: {bag_path: bags/walker9.mcap}

A value comes from, lowest first: the config dataclass's default, the model's policy
(``exo_plant.policy``), the file, and flags (``load_scenario``'s ``overrides``, each applied to
every node that takes the key). This module is the one place where that precedence is written
for files and flags; a node applies the same policy to its declared defaults, and ROS puts the
file and ``-p`` over them, so a node started from the file runs the same scenario (tested).

The keys the plant and the controller must agree on (``MATCHED_KEYS``: the model, its
reference and the control grid) belong in ``/**``: a file that gives them differently to the
two is refused, naming the key, as is an unknown section or key (with the valid names), a key
given both in ``/**`` and in a node's own section, and a value of the wrong type.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path

import yaml

from exo_controllers.config import ControllerConfig, ControllerNodeOptions, controller_keys
from exo_controllers.registry import law_names
from exo_controllers.settings import IMPEDANCE_PRESETS, ImpedanceSettings
from exo_core import yaml_text
from exo_core.config import nearest, shown, unknown_key
from exo_core.errors import ParameterError, ScenarioError
from exo_plant.config import PlantConfig, PlantNodeOptions
from exo_plant.perturbation import PerturbationConfig, PerturbationNodeOptions
from exo_plant.policy import model_policy

SHARED = "/**"
PLANT = "plant"
PERTURBATION = "perturbation"
RECORDER = "recorder"
PACKAGE = "exo_bringup"
# The recorder's parameters (exo_bag.nodes.recorder_node; tests/test_recorder_node.py checks
# that they are the ones it declares).
RECORDER_KEYS = (
    "bag_path",
    "topics",
    "types",
    "metadata_json",
    "chunk_size",
    "flush_period_s",
    "drain_period_s",
    "status_period_s",
)
# Parameters every rclpy node has.
ROS_KEYS = ("use_sim_time",)
# What the plant's and the controller's copies must share: the reference and its grid.
# What an --impedance file may set: the impedance law's own parameters.
IMPEDANCE_KEYS = tuple(f.name for f in fields(ImpedanceSettings))
MATCHED_KEYS = (
    "model",
    "duration_s",
    "phases",
    "control_period_s",
    "reference_amplitudes_deg",
    "reference_period_s",
    "gait",
)


def _names(*classes: type) -> tuple[str, ...]:
    return tuple(f.name for cls in classes for f in fields(cls))


PLANT_KEYS = _names(PlantConfig, PlantNodeOptions)
PERTURBATION_KEYS = _names(PerturbationConfig, PerturbationNodeOptions)


def node_keys(node: str) -> tuple[str, ...]:
    """The parameters node ``node`` declares (besides ROS's own)."""
    if node == PLANT:
        return PLANT_KEYS
    if node == PERTURBATION:
        return PERTURBATION_KEYS
    if node == RECORDER:
        return RECORDER_KEYS
    if node in law_names():
        return (*controller_keys(node), *_names(ControllerNodeOptions))
    raise ScenarioError(
        f"unknown section {node!r}{nearest(node, section_names())}; "
        f"sections: {', '.join(section_names())}"
    )


def section_names() -> tuple[str, ...]:
    """Every section a scenario file may have."""
    return (SHARED, PLANT, *law_names(), PERTURBATION, RECORDER)


@dataclass(frozen=True)
class Scenario:
    """A run: plant, controller, perturbation and recording, each validated.

    Attributes:
        plant, controller, perturbation: the run's configurations.
        plant_options, controller_options, perturbation_options: the nodes' own parameters.
        recorder: the recorder's parameters as given (``RECORDER_KEYS``; ``bag_path`` may be
            left to the command that records).
        source: where it came from (a file's path, or ``flags``).
    """

    plant: PlantConfig
    controller: ControllerConfig
    perturbation: PerturbationConfig = field(default_factory=PerturbationConfig)
    plant_options: PlantNodeOptions = field(default_factory=PlantNodeOptions)
    controller_options: ControllerNodeOptions = field(default_factory=ControllerNodeOptions)
    perturbation_options: PerturbationNodeOptions = field(default_factory=PerturbationNodeOptions)
    recorder: Mapping[str, object] = field(default_factory=dict)
    source: str = "flags"

    @property
    def perturbed(self) -> bool:
        """Whether a perturbation node is part of the graph."""
        return self.perturbation.kind != "none"

    def node_parameters(self) -> dict[str, dict[str, object]]:
        """Every node's parameters, all explicit: ``{node name: {key: value}}``.

        What the in-process graph and the launch file give the nodes. Empty lists are left out
        (the nodes' own default is the same empty list).
        """
        out = {
            PLANT: flat_parameters(self.plant, self.plant_options),
            self.controller.controller: {
                k: v
                for k, v in flat_parameters(self.controller, self.controller_options).items()
                if k != "controller"
            },
        }
        if self.perturbed:
            out[PERTURBATION] = flat_parameters(self.perturbation, self.perturbation_options)
        if self.recorder:
            out[RECORDER] = dict(self.recorder)
        return out

    def to_yaml(self) -> str:
        """This scenario as a parameter file (every value explicit, one section per node)."""
        doc = {name: {"ros__parameters": p} for name, p in self.node_parameters().items()}
        return str(yaml.safe_dump(doc, sort_keys=False))


def flat_parameters(*configs: object) -> dict[str, object]:
    """The fields of config dataclasses as ROS parameter values.

    Tuples become lists; empty ones are left out (rcl has no typed empty array, and the node's
    own default is the same empty one).
    """
    out: dict[str, object] = {}
    for config in configs:
        _flatten(asdict(config), out)  # type: ignore[call-overload]
    return out


def _flatten(values: Mapping[str, object], out: dict[str, object]) -> None:
    """``values`` into ``out``; a nested config (a law's ``settings``) gives its own keys."""
    for key, value in values.items():
        if isinstance(value, Mapping):
            _flatten(value, out)
            continue
        if isinstance(value, tuple):
            if not value:
                continue
            value = list(value)
        out[key] = value


def find_scenario(spec: str | Path) -> Path:
    """A scenario file: ``spec`` as a path, else an installed scenario of that name."""
    path = Path(spec)
    if path.is_file():
        return path
    installed = installed_scenarios()
    name = str(spec).removesuffix(".yaml")
    if name in installed:
        return installed[name]
    known = ", ".join(sorted(installed)) or "none installed"
    raise ScenarioError(f"scenario {str(spec)!r}: neither a file nor an installed one ({known})")


def installed_scenarios() -> dict[str, Path]:
    """``{name: path}`` of the scenario files under ``share/exo_bringup/config``."""
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        share = Path(get_package_share_directory(PACKAGE)) / "config"
    except PackageNotFoundError:
        return {}
    return {p.stem: p for p in sorted(share.glob("*.yaml"))}


def read_sections(path: Path) -> dict[str, dict[str, object]]:
    """The sections of a ROS 2 parameter file: ``{node name: parameters}``, checked.

    Node names may be written with or without the leading ``/``; namespaced nodes and sections
    other than ``section_names()`` are refused.
    """
    try:
        text = path.read_bytes().decode("utf-8")
    except OSError as err:
        raise ScenarioError(f"cannot read {path}: {err.strerror or err}") from None
    except UnicodeDecodeError as err:
        raise ScenarioError(f"{path}: not UTF-8 text (byte {err.start})") from None
    return sections_from_document(yaml_text.load(text, str(path)), str(path))


def sections_from_document(doc: object, where: str) -> dict[str, dict[str, object]]:
    """``read_sections`` of an already parsed document."""
    if doc is None:
        return {}
    if not isinstance(doc, dict):
        raise ScenarioError(f"{where}: expected a mapping of node names to sections")
    out: dict[str, dict[str, object]] = {}
    for raw, section in doc.items():
        name = str(raw)
        name = name if name == SHARED else name.lstrip("/")
        node_keys(name) if name != SHARED else None  # unknown sections refused by name
        if not isinstance(section, dict):
            raise ScenarioError(
                f"{where}: section {name!r} must be a mapping holding 'ros__parameters', not "
                f"{shown(repr(section))}"
            )
        if set(section) != {"ros__parameters"}:
            raise ScenarioError(
                f"{where}: section {name!r} must hold exactly 'ros__parameters' "
                "(namespaced nodes are not supported)"
            )
        params = section["ros__parameters"]
        if params is None:
            params = {}
        if not isinstance(params, dict):
            raise ScenarioError(f"{where}: {name}'s ros__parameters must be a mapping")
        if name in out:
            raise ScenarioError(f"{where}: section {name!r} is given twice")
        out[name] = {str(k): v for k, v in params.items()}
    _check_keys(out, where)
    return out


def _check_keys(sections: Mapping[str, Mapping[str, object]], where: str) -> None:
    """Unknown keys, and keys given both in ``/**`` and a node's own section, are refused."""
    shared = sections.get(SHARED, {})
    every = _all_keys()
    for key in shared:
        if key not in every:
            raise unknown_key(key, shared[key], every, f"key in {where}: no node takes it")
    for name, params in sections.items():
        if name == SHARED:
            continue
        known = set(node_keys(name)) | set(ROS_KEYS)
        for key, value in params.items():
            if key not in known:
                raise unknown_key(key, value, known, f"{name} parameter in {where}")
            if key in shared:
                raise ParameterError(
                    key, value, f"{where}: given in both '/**' and '{name}'; give it once"
                )


def _all_keys() -> set[str]:
    """Every key some node of a scenario takes."""
    return set(ROS_KEYS).union(*(node_keys(n) for n in section_names() if n != SHARED))


def _node_values(
    sections: Mapping[str, Mapping[str, object]],
    node: str,
    overrides: Mapping[str, object],
) -> dict[str, object]:
    """What node ``node`` reads: ``/**`` and its own section, then the overrides it takes."""
    keys = node_keys(node)
    values = {k: v for k, v in sections.get(SHARED, {}).items() if k in keys}
    values.update({k: v for k, v in sections.get(node, {}).items() if k in keys})
    values.update({k: v for k, v in overrides.items() if k in keys})
    return values


def _split(values: Mapping[str, object], cls: type) -> dict[str, object]:
    names = {f.name for f in fields(cls)}
    return {k: v for k, v in values.items() if k in names}


def load_scenario(
    source: str | Path | None = None,
    overrides: Mapping[str, object] | None = None,
    controller: str | None = None,
    impedance: str | None = None,
    replaced_controller: bool = False,
) -> Scenario:
    """The scenario of a file (a path or an installed name) with ``overrides`` over it.

    Args:
        source: a scenario file or the name of an installed one; None: defaults only.
        overrides: flag values by parameter name, each applied to every node that takes it
            (``seed`` reaches the plant and the perturbation, ``model`` the plant and the
            controller).
        controller: the controller to run; None: the plant's ``controller`` parameter, else the
            model's own (``ModelPolicy.controller``; ``_controller_name``). The plant asks the
            controller that runs (its ``controller`` is set to it) unless the file's plant
            section names one and no flag does.
        impedance: ``impedance``'s parameters: a preset name or a parameter file of them.
        replaced_controller: a node of the user's own replaces the scenario's controller
            (``exo_bringup.testing``): the file's controller sections do not run, and the
            scenario takes the model's own controller (``ModelPolicy.controller``) as a
            placeholder, so that a file with several sections needs no choice.
    """
    overrides = dict(overrides or {})
    unknown = sorted(set(overrides) - _all_keys())
    if unknown:
        hints = "".join(nearest(k, _all_keys()) for k in unknown[:1])
        raise ScenarioError(f"unknown scenario parameter(s): {', '.join(unknown)}{hints}")
    where = "flags"
    sections: dict[str, dict[str, object]] = {}
    if source is not None:
        path = find_scenario(source)
        where = str(path)
        sections = read_sections(path)
    plant_values = _node_values(sections, PLANT, overrides)
    plant = _plant(plant_values)
    if replaced_controller:
        if controller is not None:
            raise ScenarioError("a replaced controller takes no --controller")
        controller = model_policy(plant[0].model).controller
    chosen = "controller" in plant_values  # the plant's section (or /**) names whom it asks
    name = _controller_name(sections, controller, plant, chosen)
    if controller is not None or not chosen:  # the plant asks the scenario's controller
        plant = (plant[0], replace(plant[1], controller=name))
    ctrl_values = _node_values(sections, name, overrides)
    if impedance is not None:
        if name != "impedance":
            raise ScenarioError(f"--impedance is for the impedance controller, not {name}")
        ctrl_values.update(impedance_values(impedance))
    ctrl, ctrl_options = _controller(name, ctrl_values)
    _check_matched(plant, ctrl, ctrl_options, name, where)
    pert_values = _node_values(sections, PERTURBATION, overrides)
    recorder = _node_values(sections, RECORDER, overrides)
    return Scenario(
        plant=plant[0],
        controller=ctrl,
        perturbation=PerturbationConfig.from_mapping(_split(pert_values, PerturbationConfig)),
        plant_options=plant[1],
        controller_options=ctrl_options,
        perturbation_options=PerturbationNodeOptions.from_mapping(
            _split(pert_values, PerturbationNodeOptions)
        ),
        recorder=recorder,
        source=where,
    )


def _plant(values: Mapping[str, object]) -> tuple[PlantConfig, PlantNodeOptions]:
    """The plant's config: the model's policy under what was given."""
    given = _split(values, PlantConfig)
    first = PlantConfig.from_mapping(
        {k: v for k, v in given.items() if k in ("model", "duration_s")}
    )
    defaults = model_policy(first.model).plant_defaults(first.duration_s)
    config = PlantConfig.from_mapping({**defaults, **given})
    return config, PlantNodeOptions.from_mapping(_split(values, PlantNodeOptions))


def _controller_name(
    sections: Mapping[str, object],
    controller: str | None,
    plant: tuple[PlantConfig, PlantNodeOptions],
    chosen: bool,
) -> str:
    """The scenario's controller: ``controller`` (a flag), else the plant's ``controller``.

    Else the model's own (``ModelPolicy.controller``), which is what a plant started from the
    file with ``ros2 run`` asks for (its ``controller`` default): so a file whose controller
    sections do not include the model's own is refused unless the plant's section names one
    (``chosen``; "" asks any controller and takes the file's only section), else the plant
    started by hand would wait for a controller the file does not run.
    """
    present = controller_names_in(sections)
    name = controller or plant[1].controller
    if not name:
        own = model_policy(plant[0].model).controller
        if len(present) > 1:
            raise ScenarioError(
                f"the scenario has sections for {', '.join(present)}: choose one "
                "(--controller, or controller:= in the launch file)"
            )
        if present and present[0] != own and not chosen:
            raise ScenarioError(
                f"the scenario's controller section is {present[0]}, but a plant started from "
                f"the file asks {plant[0].model}'s own controller, {own}: name it in the "
                f"plant's section (controller: {present[0]}) or choose with --controller"
            )
        name = present[0] if present else own
    if name not in law_names():
        raise ParameterError("controller", name, f"must be one of {', '.join(law_names())}")
    return name


def _controller(
    name: str, values: Mapping[str, object]
) -> tuple[ControllerConfig, ControllerNodeOptions]:
    """The controller's config: the model's policy under what was given."""
    options = ControllerNodeOptions.from_mapping(_split(values, ControllerNodeOptions))
    keys = controller_keys(name)
    given = {k: v for k, v in values.items() if k in keys}
    model = PlantConfig.from_mapping({k: v for k, v in given.items() if k == "model"}).model
    defaults = model_policy(model).controller_defaults(options.duration_s)
    config = ControllerConfig.from_mapping({**defaults, **given, "controller": name})
    return config, options


def _check_matched(
    plant: tuple[PlantConfig, PlantNodeOptions],
    ctrl: ControllerConfig,
    options: ControllerNodeOptions,
    name: str,
    where: str,
) -> None:
    for key in MATCHED_KEYS:
        mine = getattr(plant[0], key)
        theirs = getattr(options if key == "duration_s" else ctrl, key)
        if mine != theirs:
            raise ParameterError(
                key,
                f"plant {mine!r}, {name} {theirs!r}",
                f"{where}: the plant and the controller must agree; give it once, in '/**'",
            )


def impedance_values(spec: str) -> dict[str, object]:
    """``impedance``'s parameters: a preset name, or a file (flat, or an ``impedance:`` section).

    A file with no impedance parameter in it is refused (it would run as the default preset).
    """
    if spec in IMPEDANCE_PRESETS:
        return {"impedance_preset": spec}
    path = Path(spec)
    if not path.is_file():
        raise ScenarioError(
            f"--impedance {spec!r}: neither a preset ({', '.join(IMPEDANCE_PRESETS)}) nor a file"
        )
    try:
        doc = yaml_text.load(path.read_bytes().decode("utf-8"), f"--impedance {path}")
    except (OSError, UnicodeDecodeError):
        raise ScenarioError(f"--impedance {path}: not a readable YAML file") from None
    if isinstance(doc, dict) and any(str(k).lstrip("/") == "impedance" for k in doc):
        values: dict[str, object] = sections_from_document(doc, str(path)).get("impedance", {})
    elif isinstance(doc, dict):
        values = {str(k): v for k, v in doc.items()}
    else:
        raise ScenarioError(f"--impedance {path}: expected a mapping of parameters")
    known = set(IMPEDANCE_KEYS)
    for key, value in values.items():
        if key not in known:
            raise unknown_key(key, value, known, f"impedance parameter in {path}")
    if not values:
        raise ScenarioError(f"--impedance {path}: no impedance parameter in it")
    return values


def controller_names_in(sections: Iterable[str]) -> list[str]:
    """The controller sections among ``sections``, in order."""
    return [n for n in sections if n in law_names()]
