"""Maps as YAML files, loaded into a validated `MapSpec`.

Every value the paper leaves open is a named field with a unit. Loading refuses unknown
keys, wrong types, negative counts and objects outside the arena, naming the file, the
field and the bad value (`MapError`).
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

from roleswitch_robot.core.params import RobotParams
from roleswitch_robot.files import read_yaml

MAPS_DIR = Path(__file__).resolve().parent.parent / "maps"
MAP_NAMES = ("map1", "map2", "map3", "map4", "map5", "map6", "map7", "lab")


ROBOT_CLEARANCE = 0.5   # [m] free space an obstacle must leave around the base and the start point


class MapError(ValueError):
    """A map file is malformed; the message names the file, the field and the value."""


@dataclasses.dataclass(frozen=True)
class Patch:
    x: float          # [m] centre
    y: float          # [m]
    radius: float     # [m] mines lie uniformly in this disk
    mines: int        # how many mines (patches of one map need not be even)
    marked: bool      # starts with a marker at its centre


@dataclasses.dataclass(frozen=True)
class Obstacle:
    x: float
    y: float
    radius: float     # [m] obstacles are vertical cylinders


@dataclasses.dataclass(frozen=True)
class MapSpec:
    name: str
    description: str
    width: float                 # [m] arena x extent, walls at x=0 and x=width
    height: float                # [m] arena y extent
    base_x: float                # [m] home base (storage area) centre
    base_y: float
    base_radius: float           # [m] a mine dropped within this distance is delivered
    start_x: float               # [m] centre of the robots' starting cluster
    start_y: float
    start_spacing: float         # [m] grid spacing of the starting cluster
    start_heading: float         # [rad] initial heading of every robot
    patches: tuple[Patch, ...]
    obstacles: tuple[Obstacle, ...]
    hazard_max_interval: int     # [iterations] max time between terrain hazards, per robot (uniform on [1, max])
    enemy_x: float               # [m] where the enemy first waits (on the edge)
    enemy_y: float
    enemy_speed: float           # [m/s] while hunting and retreating
    enemy_wait: int              # [iterations] wait at the edge before attacking again
    enemy_first_wait: int        # [iterations] wait before the first attack
    intercept_radius: float      # [m] a soldier this close removes the enemy
    kill_radius: float           # [m] the enemy kills a robot this close (paper: 0.1 m)
    sense_range: float           # [m] range at which poles (enemy, base, markers, robots) are seen
    mine_sense_range: float      # [m] range at which a mine is seen
    dead_pole: bool              # lab: the operator places a "dead robot" pole instead of hazards
    dead_pole_x: float           # [m] where the operator's pole stands when placed
    dead_pole_y: float
    robot: tuple[tuple[str, float], ...] = ()   # the map's robot: RobotParams fields that differ from the defaults
    dead_load: str = "keep"      # what a robot killed or stuck while carrying does with its mine (DEAD_LOADS)

    def robot_params(self, visited_map: str = "arena") -> RobotParams:
        """The robots of this map (engine and node graph alike): RobotParams with the map's
        `robot:` section applied. visited_map "arena" (the default): their visited map knows
        the arena (docs/MODEL.md "the searching stall"; odom = world in simulation), unless
        the `robot:` section says otherwise (the lab's robots know none); "literal": blind
        to the arena's walls, the rule before the fix."""
        own = dict(self.robot)
        params = RobotParams().replace(**own)
        if visited_map == "arena":
            return params.replace(arena_width=own.get("arena_width", self.width),
                                  arena_height=own.get("arena_height", self.height))
        if visited_map == "literal":
            return blind_to_arena(params)
        raise ValueError(f"visited_map must be one of {', '.join(VISITED_MAPS)}, got {visited_map!r}")

    @property
    def mines_total(self) -> int:
        return sum(p.mines for p in self.patches)


# The world settings a user changes on a run without writing a map: each is a MapSpec field,
# a world_sim parameter of the same name (0 = the map's own) and the engine's value through
# world_params. (name, type, description); every one must be > 0.
WORLD_SETTINGS: tuple[tuple[str, type, str], ...] = (
    ("enemy_speed", float, "[m/s] the enemy's speed while hunting and retreating"),
    ("intercept_radius", float, "[m] a SOLDIER this close removes the enemy"),
    ("hazard_max_interval", int, "[iterations] the longest time between terrain hazards, per robot"),
)


def with_settings(spec: MapSpec, values: dict) -> MapSpec:
    """`spec` with the WORLD_SETTINGS in `values` (a name missing, or 0: the map's own);
    MapError naming a setting that is unknown or not > 0."""
    known = {name: kind for name, kind, _ in WORLD_SETTINGS}
    changes = {}
    for name, v in values.items():
        if name not in known:
            raise MapError(f"unknown world setting {name!r}; expected one of {', '.join(known)}")
        if v == 0:
            continue
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise MapError(f"world setting {name} must be > 0 (0: the map's), got {v!r}")
        changes[name] = known[name](v)
    return dataclasses.replace(spec, **changes) if changes else spec


DEAD_LOADS = ("drop", "keep")   # a dead carrier's mine: left on the ground where it died, or kept on the magnet
VISITED_MAPS = ("arena", "literal")     # AVOID_PAST knowing the arena's walls (the fix), or blind to them


def blind_to_arena(params: RobotParams) -> RobotParams:
    """`params` whose visited map knows no arena (AVOID_PAST as before the searching-stall fix)."""
    return params.replace(arena_width=0.0, arena_height=0.0)


# Field -> (type, default or REQUIRED, check). Types are what YAML gives.
REQUIRED = object()
_TOP = {
    "name": (str, REQUIRED), "description": (str, ""),
    "arena": (dict, REQUIRED), "base": (dict, REQUIRED), "start": (dict, REQUIRED),
    "patches": (list, REQUIRED), "obstacles": (list, []), "hazards": (dict, REQUIRED),
    "enemy": (dict, REQUIRED), "sensing": (dict, {}), "dead_pole": (dict, {}), "robot": (dict, {}),
}
_SECTIONS = {
    "arena": {"width": (float, REQUIRED), "height": (float, REQUIRED)},
    "base": {"x": (float, REQUIRED), "y": (float, REQUIRED), "radius": (float, 1.5)},
    "start": {"x": (float, REQUIRED), "y": (float, REQUIRED), "spacing": (float, 1.0), "heading": (float, 0.0)},
    "hazards": {"max_interval": (int, REQUIRED)},
    "enemy": {"x": (float, REQUIRED), "y": (float, REQUIRED), "speed": (float, 0.5), "wait": (int, 3000),
              "first_wait": (int, 3000), "intercept_radius": (float, 1.0), "kill_radius": (float, 0.1)},
    "sensing": {"range": (float, 30.0), "mine_range": (float, 3.0)},
    "dead_pole": {"enabled": (bool, False), "x": (float, 0.0), "y": (float, 0.0)},
    "patch": {"x": (float, REQUIRED), "y": (float, REQUIRED), "radius": (float, REQUIRED),
              "mines": (int, REQUIRED), "marked": (bool, False)},
    "obstacle": {"x": (float, REQUIRED), "y": (float, REQUIRED), "radius": (float, REQUIRED)},
}


def _fail(src: str, field: str, msg: str) -> MapError:
    return MapError(f"{src}: field '{field}': {msg}")


def _value(src: str, field: str, raw: Any, typ: type) -> Any:
    if typ is float:
        if isinstance(raw, bool) or not isinstance(raw, (int, float)):
            raise _fail(src, field, f"expected a number, got {raw!r}")
        if not math.isfinite(raw):
            raise _fail(src, field, f"expected a finite number, got {raw!r}")
        return float(raw)
    if typ is int:
        if isinstance(raw, bool) or not isinstance(raw, int):
            raise _fail(src, field, f"expected an integer, got {raw!r}")
        return raw
    if not isinstance(raw, typ):
        raise _fail(src, field, f"expected {typ.__name__}, got {raw!r}")
    return raw


def _section(src: str, prefix: str, raw: Any, schema: dict) -> dict:
    if not isinstance(raw, dict):
        raise _fail(src, prefix, f"expected a mapping, got {raw!r}")
    unknown = sorted(set(raw) - set(schema))
    if unknown:
        raise _fail(src, f"{prefix}.{unknown[0]}" if prefix else unknown[0],
                    f"unknown key (known: {', '.join(schema)})")
    out = {}
    for key, (typ, default) in schema.items():
        field = f"{prefix}.{key}" if prefix else key
        if key not in raw:
            if default is REQUIRED:
                raise _fail(src, field, "missing")
            out[key] = default
        else:
            out[key] = _value(src, field, raw[key], typ)
    return out


def parse_map(data: Any, src: str = "<map>") -> MapSpec:
    top = _section(src, "", data, _TOP)
    sec = {k: _section(src, k, top[k], _SECTIONS[k]) for k in ("arena", "base", "start", "hazards", "enemy",
                                                               "sensing", "dead_pole")}
    w, h = sec["arena"]["width"], sec["arena"]["height"]

    def positive(field: str, v: float, allow_zero: bool = False) -> None:
        if v < 0 or (v == 0 and not allow_zero):
            raise _fail(src, field, f"must be {'>= 0' if allow_zero else '> 0'}, got {v!r}")

    def inside(field: str, x: float, y: float) -> None:
        if not (0.0 <= x <= w and 0.0 <= y <= h):
            raise _fail(src, field, f"({x}, {y}) is outside the {w} x {h} m arena")

    positive("arena.width", w)
    positive("arena.height", h)
    positive("base.radius", sec["base"]["radius"])
    inside("base", sec["base"]["x"], sec["base"]["y"])
    inside("start", sec["start"]["x"], sec["start"]["y"])
    positive("start.spacing", sec["start"]["spacing"])
    positive("hazards.max_interval", sec["hazards"]["max_interval"])
    e = sec["enemy"]
    inside("enemy", e["x"], e["y"])
    for f in ("speed", "intercept_radius", "kill_radius"):
        positive(f"enemy.{f}", e[f])
    for f in ("wait", "first_wait"):
        positive(f"enemy.{f}", e[f], allow_zero=True)
    positive("sensing.range", sec["sensing"]["range"])
    positive("sensing.mine_range", sec["sensing"]["mine_range"])
    if sec["dead_pole"]["enabled"]:
        inside("dead_pole", sec["dead_pole"]["x"], sec["dead_pole"]["y"])

    robot = _robot_section(src, top["robot"])
    patches = []
    for i, raw in enumerate(top["patches"]):
        p = _section(src, f"patches[{i}]", raw, _SECTIONS["patch"])
        positive(f"patches[{i}].radius", p["radius"])
        positive(f"patches[{i}].mines", p["mines"], allow_zero=True)
        if not (p["radius"] <= p["x"] <= w - p["radius"] and p["radius"] <= p["y"] <= h - p["radius"]):
            raise _fail(src, f"patches[{i}]", f"disk at ({p['x']}, {p['y']}) radius {p['radius']} is outside the arena")
        patches.append(Patch(**p))
    if not patches:
        raise _fail(src, "patches", "a map needs at least one patch")
    if sum(p.mines for p in patches) == 0:
        raise _fail(src, "patches", "a map needs at least one mine")
    obstacles = []
    for i, raw in enumerate(top["obstacles"]):
        o = _section(src, f"obstacles[{i}]", raw, _SECTIONS["obstacle"])
        positive(f"obstacles[{i}].radius", o["radius"])
        inside(f"obstacles[{i}]", o["x"], o["y"])
        # a robot must be able to stand at the start and drive into the base
        for what, (px, py) in (("base", (sec["base"]["x"], sec["base"]["y"])),
                               ("start", (sec["start"]["x"], sec["start"]["y"]))):
            if math.hypot(o["x"] - px, o["y"] - py) < o["radius"] + ROBOT_CLEARANCE:
                raise _fail(src, f"obstacles[{i}]", f"disk at ({o['x']}, {o['y']}) radius {o['radius']} covers the "
                            f"{what} at ({px}, {py}) (keep it {ROBOT_CLEARANCE} m clear)")
        obstacles.append(Obstacle(**o))
    return MapSpec(
        name=top["name"], description=top["description"], width=w, height=h,
        base_x=sec["base"]["x"], base_y=sec["base"]["y"], base_radius=sec["base"]["radius"],
        start_x=sec["start"]["x"], start_y=sec["start"]["y"], start_spacing=sec["start"]["spacing"],
        start_heading=sec["start"]["heading"], patches=tuple(patches), obstacles=tuple(obstacles),
        hazard_max_interval=sec["hazards"]["max_interval"], enemy_x=e["x"], enemy_y=e["y"],
        enemy_speed=e["speed"], enemy_wait=e["wait"], enemy_first_wait=e["first_wait"],
        intercept_radius=e["intercept_radius"], kill_radius=e["kill_radius"],
        sense_range=sec["sensing"]["range"], mine_sense_range=sec["sensing"]["mine_range"],
        dead_pole=sec["dead_pole"]["enabled"], dead_pole_x=sec["dead_pole"]["x"], dead_pole_y=sec["dead_pole"]["y"],
        robot=robot)


def _robot_section(src: str, raw: Any) -> tuple[tuple[str, float], ...]:
    """`robot:` - RobotParams fields (numbers) for this map's robots, checked by RobotParams."""
    if not isinstance(raw, dict):
        raise _fail(src, "robot", f"expected a mapping of robot parameters, got {raw!r}")
    known = {f.name for f in dataclasses.fields(RobotParams)}
    out = []
    for key, v in raw.items():
        if key not in known:
            raise _fail(src, f"robot.{key}", f"unknown robot parameter (known: {', '.join(sorted(known))})")
        out.append((key, _value(src, f"robot.{key}", v, float)))
    try:
        RobotParams().replace(**dict(out)).array()
    except ValueError as e:
        raise _fail(src, "robot", str(e)) from None
    return tuple(out)


def load_map(name_or_path: str | Path) -> MapSpec:
    """A shipped map by name ('map1'..'map7', 'lab', or '1'..'7'), or a YAML file path."""
    s = str(name_or_path)
    if s.isdigit():
        s = f"map{s}"
    path = Path(s)
    if not path.suffix:
        path = MAPS_DIR / f"{s}.yaml"
        if not path.exists():
            raise MapError(f"unknown map {name_or_path!r}; shipped maps: {', '.join(MAP_NAMES)} (or give a .yaml path)")
    return parse_map(read_yaml(path, MapError), str(path))
