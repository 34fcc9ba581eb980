"""Robot parameters: one float64 row, every entry named, with its unit and why.

`RobotParams` is the readable form (a dataclass a node fills from ROS parameters and the
engine from a config); `.array()` packs it for the compiled core, where each field is
read by its index constant (P_<NAME>).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from .slots import Slots


def _field(default: float, doc: str):
    """A RobotParams field with its documentation (unit, meaning, source): what a node's
    ROS parameter of the same name describes itself with."""
    return dataclasses.field(default=default, metadata={"doc": doc})


@dataclasses.dataclass(frozen=True, kw_only=True)
class RobotParams:
    # --- triggers (PAPER §3) ---
    detect_range: float = _field(30.0, "[m] Detect_Enemy / Detect_Dead range (paper: 30.0 m)")
    safety_margin: float = _field(3.0, "[m] Is_Invasion / Is_DieOff: one object this close is enough [open]")
    # --- sensing of the other objects (MissionLab DETECT_OBJECT ranges are [open]) ---
    mine_range: float = _field(3.0, "[m] mines are small: seen only close up, so foragers must explore")
    # --- motion (Pioneer2-DXE) ---
    max_speed: float = _field(0.5, "[m/s] a safe Pioneer2-DXE speed (hardware max ~1.6 m/s)")
    max_turn: float = _field(1.75, "[rad/s] about 100 deg/s")
    turn_gain: float = _field(2.5, "[1/s] angular rate per rad of heading error")
    dt: float = _field(0.1, "[s] one iteration: 0.05 m per iteration at max_speed")
    # --- motor schemas: gains of the weighted sums (PAPER §5) ---
    avoid_gain: float = _field(1.5, "AVOID_OBSTACLES weight")
    sphere_of_influence: float = _field(1.2, "[m] obstacles farther than this (from the robot's surface) are ignored")
    avoid_safety: float = _field(0.1, "[m] surface distance at which repulsion is maximal")
    wander_gain: float = _field(0.4, "WANDER weight")
    wander_persistence: float = _field(30.0, "[iterations] a wander direction is kept this long")
    move_to_gain: float = _field(1.0, "MOVE_TO weight")
    avoid_past_gain: float = _field(0.8, "AVOID_PAST weight (EXPLORE)")
    past_cell: float = _field(2.0, "[m] cell of the per-robot visited map")
    herd_gain: float = _field(0.6, "MOVE_TO(centre of the group) weight in HERDING")
    herd_wander_gain: float = _field(0.6, "WANDER weight in HERDING")
    herd_distance: float = _field(4.0, "[m] no pull to the group centre closer than this")
    # --- object handling (PAPER: 0.1 m thresholds) ---
    near_marker: float = _field(0.1, "[m] 'when near it (< 0.1 m)'")
    pickup_reach: float = _field(0.35, "[m] centre-to-mine distance at which the electromagnet grabs (radius 0.25 + 0.1)")
    base_drop_radius: float = _field(0.4, "[m] drop when this close to the base pole: inside even the lab's 0.5 m basket")
    fix_reach: float = _field(0.6, "[m] centre-to-centre distance of a mechanic's bump (2 * radius + 0.1)")
    marker_offset: float = _field(0.3, "[m] a marker is dropped this far from the mine, towards the robot")
    enemy_track_timeout: float = _field(50.0, "[iterations] an enemy estimate older than this is forgotten")
    # --- Q-learner (PAPER §4, MissionLab QLEARN defaults) ---
    learning_rate: float = _field(0.1, "alpha")
    learning_rate_decay: float = _field(0.9, "alpha *= this once per trial")
    exploration_rate: float = _field(0.1, "epsilon (random role with this probability)")
    exploration_decay: float = _field(1.0, "epsilon *= this once per trial")
    discount: float = _field(0.8, "gamma")
    action_timeout: float = _field(300.0, "[iterations] the learner is re-consulted after this long in a role")
    reward_mine: float = _field(20.0, "reward for dropping a mine at the base (R4)")
    reward_fix: float = _field(10.0, "reward for repairing a dead robot as MECHANIC (R4)")
    q_init_low: float = _field(1.0, "Q initialised uniformly in [low, high)")
    q_init_high: float = _field(2.0, "upper end of the initial Q range")
    learning: float = _field(1.0, "1 = learn, 0 = frozen table, greedy (pure transfer)")
    # --- markers (MissionLab's foragers marked mine patches; the paper's real robots did not) ---
    use_markers: float = _field(1.0, "1 = drop / follow / remove markers; 0 = go for a seen mine directly")
    # --- a crowded marker (docs/MODEL.md "foragers jam on a marker") ---
    marker_patience: float = _field(50.0, "[iterations] no progress towards the marker for this long (5 s) "
                                    "while within marker_crowd counts as near it; 0 = only near_marker (the jam)")
    marker_crowd: float = _field(1.0, "[m] within this of the marker, others may block the last 0.1 m")
    # --- the arena the visited map knows (docs/MODEL.md "the searching stall") ---
    arena_width: float = _field(0.0, "[m] odom x extent of the arena, walls at 0 and this; 0 = unknown")
    arena_height: float = _field(0.0, "[m] odom y extent; AVOID_PAST treats cells outside as neither "
                                  "visited nor unvisited (0 = unknown: every cell counts as it is)")

    def array(self) -> np.ndarray:
        """The parameter vector the kernels read (P_* order), after checking every value
        against its range (VALID): a wrong one is named with its value."""
        vals = [float(getattr(self, f.name)) for f in dataclasses.fields(self)]
        for f, v in zip(dataclasses.fields(self), vals):
            ok, expected = _valid(f.name, v)
            if not ok:
                raise ValueError(f"robot parameter {f.name} must be {expected}, got {v}")
        if self.q_init_low > self.q_init_high:
            raise ValueError(f"robot parameters q_init_low ({self.q_init_low}) must not exceed q_init_high "
                             f"({self.q_init_high})")
        return np.array(vals, dtype=np.float64)

    def replace(self, **kw) -> RobotParams:
        unknown = set(kw) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            raise ValueError(f"unknown robot parameter(s): {', '.join(sorted(unknown))}")
        return dataclasses.replace(self, **kw)


# What each parameter may be (every other one: any finite number).
POSITIVE = {"detect_range", "safety_margin", "mine_range", "max_speed", "max_turn", "dt", "sphere_of_influence",
            "past_cell", "near_marker", "pickup_reach", "base_drop_radius", "fix_reach", "wander_persistence",
            "enemy_track_timeout", "action_timeout"}
NON_NEGATIVE = {"turn_gain", "avoid_gain", "avoid_safety", "wander_gain", "move_to_gain", "avoid_past_gain",
                "herd_gain", "herd_wander_gain", "herd_distance", "marker_offset", "marker_patience", "marker_crowd",
                "arena_width", "arena_height"}
UNIT = {"learning_rate", "learning_rate_decay", "exploration_rate", "exploration_decay", "discount"}
FLAGS = {"learning", "use_markers"}


def valid_range(name: str) -> str:
    """What parameter `name` may be, in words ('> 0', '>= 0', 'in [0, 1]', '0 or 1', 'finite')."""
    for names, words in ((POSITIVE, "> 0"), (NON_NEGATIVE, ">= 0"), (UNIT, "in [0, 1]"), (FLAGS, "0 or 1")):
        if name in names:
            return words
    return "finite"


def _valid(name: str, v: float) -> tuple[bool, str]:
    """(whether v is in parameter `name`'s range, the range in words: valid_range)."""
    if not math.isfinite(v):
        return False, "finite"
    words = valid_range(name)
    return {"> 0": v > 0.0, ">= 0": v >= 0.0, "in [0, 1]": 0.0 <= v <= 1.0, "0 or 1": v in (0.0, 1.0),
            "finite": True}[words], words


# Index constants P_<NAME> (compile-time constants inside numba functions); a test checks
# they match the dataclass field order.
_param = Slots()
P_DETECT_RANGE = _param()
P_SAFETY_MARGIN = _param()
P_MINE_RANGE = _param()
P_MAX_SPEED = _param()
P_MAX_TURN = _param()
P_TURN_GAIN = _param()
P_DT = _param()
P_AVOID_GAIN = _param()
P_SPHERE_OF_INFLUENCE = _param()
P_AVOID_SAFETY = _param()
P_WANDER_GAIN = _param()
P_WANDER_PERSISTENCE = _param()
P_MOVE_TO_GAIN = _param()
P_AVOID_PAST_GAIN = _param()
P_PAST_CELL = _param()
P_HERD_GAIN = _param()
P_HERD_WANDER_GAIN = _param()
P_HERD_DISTANCE = _param()
P_NEAR_MARKER = _param()
P_PICKUP_REACH = _param()
P_BASE_DROP_RADIUS = _param()
P_FIX_REACH = _param()
P_MARKER_OFFSET = _param()
P_ENEMY_TRACK_TIMEOUT = _param()
P_LEARNING_RATE = _param()
P_LEARNING_RATE_DECAY = _param()
P_EXPLORATION_RATE = _param()
P_EXPLORATION_DECAY = _param()
P_DISCOUNT = _param()
P_ACTION_TIMEOUT = _param()
P_REWARD_MINE = _param()
P_REWARD_FIX = _param()
P_Q_INIT_LOW = _param()
P_Q_INIT_HIGH = _param()
P_LEARNING = _param()
P_USE_MARKERS = _param()
P_MARKER_PATIENCE = _param()
P_MARKER_CROWD = _param()
P_ARENA_WIDTH = _param()
P_ARENA_HEIGHT = _param()
N_PARAMS = _param.count

# Reward functions of Table 3: (reward for a fixed robot, reward for a collected mine).
REWARD_FUNCTIONS = {"R1": (50.0, 10.0), "R2": (20.0, 10.0), "R3": (20.0, 20.0), "R4": (10.0, 20.0), "R5": (10.0, 50.0)}
DEFAULT_REWARD_FN = "R4"


def with_reward_fn(params: RobotParams, name: str) -> RobotParams:
    if name not in REWARD_FUNCTIONS:
        raise ValueError(f"unknown reward function {name!r}; expected one of {', '.join(REWARD_FUNCTIONS)}")
    fix, mine = REWARD_FUNCTIONS[name]
    return params.replace(reward_fix=fix, reward_mine=mine)
