"""Values as a configuration takes them: numbers in range, YAML read as ROS reads it."""

from __future__ import annotations

import math

import pytest

from exo_core import yaml_text
from exo_core.config import INT64, convert_value
from exo_core.errors import ParameterError, ScenarioError


@pytest.mark.parametrize("value", [10**20, -(2**63) - 1, 1e20])
def test_an_integer_past_int64_is_refused_by_its_rule(value: object) -> None:
    """A ROS integer parameter is an int64: a larger seed is refused, not an OverflowError."""
    with pytest.raises(ParameterError, match=r"'seed' = .*: must be an integer within \["):
        convert_value("seed", value, int)


@pytest.mark.parametrize("value", [INT64[0], INT64[1], 0, 7.0])
def test_an_int64_is_an_integer(value: object) -> None:
    assert convert_value("seed", value, int) == int(value)  # type: ignore[call-overload]


@pytest.mark.parametrize("value", [math.inf, math.nan, 1.5, "3", True])
def test_what_is_no_integer_says_so(value: object) -> None:
    with pytest.raises(ParameterError, match=r"must be an integer$"):
        convert_value("seed", value, int)


def test_an_integer_past_the_doubles_is_refused_not_overflowed() -> None:
    with pytest.raises(ParameterError, match=r"within \+-1.8e308"):
        convert_value("duration_s", 10**400, float)
    with pytest.raises(ParameterError, match=r"within \+-1.8e308"):
        convert_value("Q", [1.0, 10**400], tuple)


def test_exponent_floats_are_floats_as_rcl_reads_them() -> None:
    """YAML 1.1 (PyYAML) reads ``1e300`` as a string; rcl's parser, and so this loader, a double."""
    doc = yaml_text.load("a: 1e300\nb: [-2E-3, 1_0e2, 1.5, 7]\nc: 1e\nd: inf\ne: x1e3\n", "f")
    assert doc == {"a": 1e300, "b": [-2e-3, 1000.0, 1.5, 7], "c": "1e", "d": "inf", "e": "x1e3"}
    assert isinstance(doc["b"][3], int)


@pytest.mark.parametrize("text", ["[" * 100_000 + "]" * 100_000, "a:\n" + "  - " * 200 + "x\n"])
def test_a_document_nested_too_deep_is_one_line(text: str) -> None:
    with pytest.raises(ScenarioError, match=r"^f.yaml: nested deeper than 64 levels at line \d+$"):
        yaml_text.load(text, "f.yaml")


@pytest.mark.parametrize("text", ["a: [1, 2", "a: b: c", "\t- x", "{a"])
def test_invalid_yaml_is_one_line_with_its_line(text: str) -> None:
    with pytest.raises(ScenarioError, match=r"^f.yaml: not valid YAML"):
        yaml_text.load(text, "f.yaml")


def test_a_document_at_the_depth_bound_loads() -> None:
    depth = yaml_text.MAX_DEPTH
    assert yaml_text.load("[" * depth + "]" * depth, "f") is not None


@pytest.mark.parametrize("rate", [1e-9, 5e3, -1.0, math.nan, math.inf])
def test_a_pace_no_run_keeps_is_refused(rate: float) -> None:
    """``--rate 1e-9`` (exo run's pace, exo replay's) was taken: twelve days a step."""
    from exo_core.config import check_rate

    with pytest.raises(ParameterError, match=r"must be 0 \(as fast as possible\) or within"):
        check_rate("rate", rate)
