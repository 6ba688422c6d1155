"""The scenario loader takes any file: a scenario, or one ``ExoError`` line, nothing else.

Random YAML documents built from the real section and key names, random values of every YAML
kind, and random bytes, from a fixed seed so that a failure reproduces.
"""

from __future__ import annotations

import math
import random
from pathlib import Path

import yaml

from exo_bringup.scenario import PLANT_KEYS, load_scenario, node_keys, section_names
from exo_core.errors import ExoError

SEED = 14
CASES = 400


def _value(rng: random.Random, depth: int = 0) -> object:
    kind = rng.randrange(9 if depth < 2 else 7)
    if kind == 0:
        return rng.randrange(-5, 20_000)
    if kind == 1:
        return rng.choice((0.0, 1e-4, 0.05, 1.0, -1.0, 1e300, math.inf, -math.inf, math.nan))
    if kind == 2:
        return rng.choice(("", "abc", "inf", "ssp4", "leg7", "walker9", "prosthesis3", "lqr"))
    if kind == 3:
        return rng.choice((True, False))
    if kind == 4:
        return None
    if kind == 5:
        return [rng.uniform(-10, 10) for _ in range(rng.randrange(0, 8))]
    if kind == 6:
        return [rng.choice((1, "a", None, 2.5)) for _ in range(rng.randrange(0, 4))]
    if kind == 7:
        return {"ros__parameters": _value(rng, depth + 1)}
    return {str(rng.randrange(9)): _value(rng, depth + 1)}


def _document(rng: random.Random) -> object:
    sections = [*section_names(), "plannt", "lqr ", "", "/*"]
    doc: dict[object, object] = {}
    for _ in range(rng.randrange(0, 4)):
        name = rng.choice(sections)
        if rng.random() < 0.2:
            doc[name] = _value(rng)
            continue
        keys = [*PLANT_KEYS, "durration_s", "seed", "Q", "kp", "controller"]
        if name in section_names() and name != "/**":
            keys += list(node_keys(name))
        params = {rng.choice(keys): _value(rng) for _ in range(rng.randrange(0, 5))}
        doc[name] = {"ros__parameters": params}
    return doc if rng.random() < 0.9 else _value(rng)


def test_random_files_give_a_scenario_or_one_exo_error(tmp_path: Path) -> None:
    rng = random.Random(SEED)
    loaded = refused = 0
    for i in range(CASES):
        path = tmp_path / f"s{i}.yaml"
        if i % 10 == 0:
            path.write_bytes(bytes(rng.randrange(256) for _ in range(rng.randrange(0, 200))))
        else:
            path.write_text(yaml.safe_dump(_document(rng)))
        try:
            load_scenario(path, {"duration_s": 0.01})
        except ExoError as err:
            refused += 1
            assert "\n" not in str(err)
            continue
        loaded += 1
    assert loaded and refused
