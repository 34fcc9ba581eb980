"""The robot's core parameters as ROS parameters, generated from their one declaration
(core.params.RobotParams): each node declares the fields it uses under the field's own
name, with its default, its documentation and its range, and reads them back as one core
parameter vector. No node declares a RobotParams field by hand."""
from __future__ import annotations

import dataclasses
from collections.abc import Iterable

import numpy as np
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from ..core.params import FLAGS, RobotParams, valid_range
from .spin import core_params, typed_param

FIELDS = {f.name: f for f in dataclasses.fields(RobotParams)}


def descriptor(name: str, live: bool = False) -> ParameterDescriptor:
    """RobotParams field `name`'s descriptor: its documentation, and its range both in the
    description and as `additional_constraints` (what `ros2 param describe` shows)."""
    words = valid_range(name)
    return ParameterDescriptor(description=f"{FIELDS[name].metadata['doc']} (robot parameter, {words})",
                               additional_constraints=words, dynamic_typing=True, read_only=not live)


def declare_robot_params(node: Node, names: Iterable[str], live: Iterable[str] = (),
                         as_bool: Iterable[str] = ()) -> list[str]:
    """Declare each field of `names`; a flag in `as_bool` is a ROS bool (true = 1). Returns the names."""
    names, live, as_bool = list(names), set(live), set(as_bool)
    unknown = [n for n in names if n not in FIELDS] + [n for n in as_bool if n not in FLAGS]
    if unknown:
        raise ValueError(f"not a robot parameter (or not a flag): {unknown[0]}")
    defaults = RobotParams()
    for name in names:
        value = float(getattr(defaults, name))
        node.declare_parameter(name, bool(value) if name in as_bool else value, descriptor(name, name in live))
    return names


def robot_param_values(node: Node, names: Iterable[str], as_bool: Iterable[str] = ()) -> dict[str, float]:
    """The declared fields' values as floats (a bool flag as 1.0 / 0.0); a wrong type stops the node."""
    as_bool = set(as_bool)
    return {n: (1.0 if typed_param(node, n, bool) else 0.0) if n in as_bool else typed_param(node, n, float)
            for n in names}


def robot_params(node: Node, names: Iterable[str], as_bool: Iterable[str] = ()) -> np.ndarray:
    """The core parameter vector: RobotParams' defaults with the node's values of `names`;
    a value out of its range stops the node in one line naming it."""
    values = robot_param_values(node, names, as_bool)
    return core_params(node, lambda: RobotParams().replace(**values).array())
