"""The choices the paper leaves open, each with the value we use and two alternatives
chosen by a criterion of their own (the robots' geometry, the paper's words, halving and
doubling where nothing else speaks), written down before any alternative was run (docs/REPRODUCTION.md "How the verdicts
move with our choices").

A choice is a field of the task that runs under it (`Task.choice`, a (name, value) pair
checked by `check`): the task's map and robots pass through `spec_of` / `params_of`, and
its engine version (experiments.version) is probed under it. Its rows therefore carry
another engine version than ours and never mix with them on resume. Nothing here is
process-wide: a pool worker receives the choice in the task.
"""
from __future__ import annotations

import dataclasses
import functools
from typing import Any

from roleswitch_robot.core.params import RobotParams

from ...world.maps import MAP_NAMES, blind_to_arena


@dataclasses.dataclass(frozen=True)
class Choice:
    name: str
    what: str                                    # what is chosen, in the paper's terms
    ours: tuple[Any, str]                        # (value, why)
    alternatives: tuple[tuple[Any, str], ...]    # ((value, why), ...)
    spec_field: str | None = None                # MapSpec field it sets, on maps 1-7 (or `maps`)
    robot_field: str | None = None               # RobotParams field it sets
    maps: tuple[str, ...] = ()                   # the maps it applies to (empty: every map but the lab)


CHOICES: dict[str, Choice] = {c.name: c for c in (
    Choice("intercept_radius", "the distance at which a SOLDIER intercepts the enemy",
           (1.0, "a robot's length beyond contact: the intercept is a meeting, not a collision"),
           ((0.6, "contact: two robot radii (0.25 m) and the paper's 0.1 m proximity"),
            (3.0, "the safety margin: the enemy inside a soldier's Is_Invasion range")),
           spec_field="intercept_radius"),
    Choice("mine_range", "the range at which a mine is seen (MissionLab's DETECT_OBJECT, not given)",
           (3.0, "small objects on the ground: seen close up, so foragers must explore"),
           ((1.5, "half: about the reach at which a camera low on the robot resolves a small object"),
            (6.0, "the lab's: the mine pole seen across a 4.9 m room")),
           spec_field="mine_sense_range", robot_field="mine_range"),
    Choice("pole_range", "the range at which poles (base, markers, robots) are seen",
           (30.0, "the paper's Detect_Enemy range, for every pole"),
           ((15.0, "half: a quarter of the arena's width"),
            (60.0, "the arena's width: every pole in sight")),
           spec_field="sense_range"),
    Choice("hazard_interval", "the maximum time between terrain hazards, per robot (uniform on [1, max])",
           (40_000, "iterations [open]: about an hour of the robots' time (docs/MODEL.md)"),
           ((20_000, "half"), (80_000, "double")),
           spec_field="hazard_max_interval"),
    Choice("action_timeout", "how long a role is kept before the learner is consulted again",
           (300.0, "MissionLab QLEARN's ActionTimeout"),
           ((150.0, "half"), (600.0, "double")),
           robot_field="action_timeout"),
    Choice("marker_patience", "how long a forager crowded at a marker waits before it counts as near",
           (50.0, "5 s: ten times the time to cover the last 0.1 m at cruise speed"),
           ((25.0, "half"), (100.0, "double")),
           robot_field="marker_patience"),
    Choice("lab_enemy_wait", "when the lab's enemy first comes (section 7's robots; a human drove it)",
           (600, "iterations (1 min): after the team has started foraging"),
           ((150, "15 s: before the first mine is delivered"), (1200, "2 min: late in a typical run")),
           spec_field="enemy_first_wait", maps=("lab",)),
    Choice("visited_map", "whether AVOID_PAST knows the arena's walls (docs/MODEL.md, the searching stall)",
           ("arena", "cells outside the arena count as the robot's own (the searching-stall fix)"),
           (("literal", "cells beyond a wall count as never visited (the results before the fix)"),),
           ),
    Choice("dead_load", "what a robot killed or stuck while carrying does with its mine",
           ("keep", "kept on the magnet, as the lab robots' metal load: no mine pole stands on the dead "
                    "robot's and hides it from the camera (docs/MODEL.md, the dead robot)"),
           (("drop", "left on the ground where the robot died: its pole stands on the dead robot's"),),
           spec_field="dead_load", maps=MAP_NAMES),
)}

Made = tuple[str, Any] | None     # a choice as a task carries it: (name, value), or None for ours


def check(name: str, value: Any) -> tuple[str, Any]:
    """(name, value) of choice `name` = `value`; ValueError naming what is wrong."""
    if name not in CHOICES:
        raise ValueError(f"unknown choice {name!r}; expected one of {', '.join(CHOICES)}")
    c = CHOICES[name]
    if value not in [v for v, _ in c.alternatives] + [c.ours[0]]:
        raise ValueError(f"choice {name}: {value!r} is neither ours ({c.ours[0]!r}) nor a written alternative")
    return name, value


def label(choice: Made) -> str:
    """'ours', or NAME=VALUE of `choice`."""
    return "ours" if choice is None else f"{choice[0]}={choice[1]}"


def parse(text: str) -> tuple[str, Any]:
    """'NAME=VALUE' -> (name, value) of a written alternative (as cli --choice and the
    sensitivity folders spell it); ValueError naming every one otherwise."""
    name, _, value = text.partition("=")
    c = CHOICES.get(name)
    for v, _ in (c.alternatives if c else ()):
        if str(v) == value:
            return name, v
    raise ValueError(f"{text!r}: expected NAME=VALUE, one of "
                     + ", ".join(f"{k}={v}" for k, ch in CHOICES.items() for v, _ in ch.alternatives))


def _applies(c: Choice, map_name: str) -> bool:
    return map_name in c.maps if c.maps else map_name != "lab"


def spec_of(spec, choice: Made):
    """The map as `choice` makes it."""
    if choice is None:
        return spec
    c = CHOICES[choice[0]]
    if c.spec_field and _applies(c, spec.name):
        return dataclasses.replace(spec, **{c.spec_field: type(getattr(spec, c.spec_field))(choice[1])})
    return spec


def params_of(spec, params: RobotParams, choice: Made) -> RobotParams:
    """A robot of map `spec` as `choice` makes it."""
    if choice is None:
        return params
    name, value = choice
    c = CHOICES[name]
    if name == "visited_map":
        return blind_to_arena(params) if value == "literal" else params
    if c.robot_field and _applies(c, spec.name):
        return params.replace(**{c.robot_field: float(value)})
    return params


@functools.cache
def changes(choice: tuple[str, Any], map_name: str) -> bool:
    """Whether `choice` changes anything of map `map_name` (its spec or its robots): the
    choice reaches a task only through spec_of and params_of, so where it changes neither,
    the engine does there what it does under ours (experiments.version then reuses ours)."""
    from ...world.maps import load_map
    spec = load_map(map_name)
    params = spec.robot_params()
    return spec_of(spec, choice) != spec or params_of(spec, params, choice) != params

