"""Declare a frozen config dataclass as ROS parameters and read it back, validated."""

from __future__ import annotations

from dataclasses import MISSING, fields
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.node import Node
from rclpy.parameter import Parameter

from exo_plant.errors import ParameterError


def declare_config(node: Node, cls: Any, skip: tuple[str, ...] = ()) -> Any:
    """Declare every field of the dataclass ``cls`` (default = its default) and build it.

    Parameters are dynamically typed so that ``-p duration_s:=2`` (an integer) is accepted; the
    dataclass's ``from_mapping`` coerces and validates, naming the parameter, value and rule.
    Tuple fields are number arrays; left unset they keep the dataclass default.
    """
    dynamic = ParameterDescriptor(dynamic_typing=True)
    values: dict[str, object] = {}
    for f in fields(cls):
        if f.name in skip:
            continue
        default = f.default if f.default is not MISSING else None
        if isinstance(default, tuple):
            try:
                node.declare_parameter(f.name, Parameter.Type.DOUBLE_ARRAY)
            except InvalidParameterTypeException:
                raise ParameterError(
                    f.name, "(not a float array)", "must be a list of floats, e.g. [1.0, 2.0]"
                ) from None
            p = node.get_parameter_or(f.name, None)
            if p is not None and p.type_ != Parameter.Type.NOT_SET:
                values[f.name] = p.value
            continue
        values[f.name] = node.declare_parameter(f.name, default, dynamic).value
    return cls.from_mapping(values)
