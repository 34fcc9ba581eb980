"""world_sim's parameters: declared with descriptors, read once at start-up, checked; a
bad value stops the node with one line naming the parameter and the value."""
from __future__ import annotations

import math

from rclpy.node import Node

from roleswitch_robot.ros.spin import param_descriptor, typed_param
from roleswitch_robot.vision import Camera

from ..vision.camera_model import preset
from ..vision.render import SENSOR_NOISE
from ..world.maps import WORLD_SETTINGS, MapError, load_map, with_settings
from .stepping import MODES

ENEMIES = ("scripted", "teleop")
PERCEPTIONS = ("camera", "geometric", "camera_sensor")

PARAMETERS = (   # name, default (its type is the parameter's), description
    ("map", "lab", "map name or YAML path"), ("robots", 2, "number of robots (/robot1..N)"),
    ("mode", "lockstep", "lockstep | realtime"), ("rate_hz", 10.0, "[Hz] realtime step rate"),
    ("lockstep_timeout", 0.5, "[s] step anyway when a robot has not answered"),
    ("resend", 0.1, "[s] lockstep: re-send the sensors of an unanswered iteration"),
    ("cmd_vel_timeout", 0.6, "[s] realtime: stop a robot whose cmd_vel went silent (RosAria 0.6 s)"),
    ("seed", 1, "random seed of the world"), ("enemy", "scripted", "scripted | teleop (/enemy/cmd_vel)"),
    ("camera_width", 320, "[px]"), ("camera_height", 240, "[px]"),
    ("camera_hfov", math.degrees(Camera().hfov), "[deg] horizontal field of view"),
    ("image_noise", SENSOR_NOISE, "[grey levels] sensor noise of rendered images"),
    ("palette", "", "palette YAML ('' = installed default)"),
    ("camera_model", "", "a real camera's degradations: '' = ideal, or a camera_model.WORST name, e.g. real_camera"),
    ("max_iterations", 1_000_000, "hard cap of the run"), ("time_limit", 0.0, "[s] wall; 0 = none"),
    ("exit_on_finish", False, "shut down when the run ends"),
    ("startup_timeout", 60.0, "[s] wait this long for every robot's first answer before running"),
    ("settle", 2.0, "[s] realtime: after every first answer, re-send iteration 0 this long before the first step"),
    ("stuck_at", [""], "scripted hazards, e.g. ['robot2:300']: robot2 gets stuck at iteration 300"),
    ("out_dir", "", "write summary.json and run.png here when the run ends ('' = no files)"),
    ("camera_participants", True, "publish each robot's camera from its own DDS participant"),
    ("perception", "camera", "camera: render each robot's images (blob_detector finds the poles) | geometric: "
                             "publish each robot's blobs from the engine's own geometric sensor (no images) | "
                             "camera_sensor: from the engine's camera sensor for camera_model (no images)"),
    ("trials", 0, "0: one run (episode 0); T >= 1: learn on the graph for T trials, trial t in episode t + 1 "
                  "(the engine's training), the robots keeping their tables"),
    ("first_trial", 0, "training: start at this trial (resume: the world, its streams and the curve so far from "
                       "checkpoint_dir/trial_K/world.json)"),
    ("checkpoint_dir", "", "training: write the world's checkpoint here at every trial boundary ('' = none)"),
    ("trace_path", "", "write every iteration's world state here (.npz) when the run ends ('' = none), "
                       "for `divergence compare`"),
)


def parse_stuck_at(items: list[str], n: int) -> dict[int, int]:
    """['robot2:300', ...] -> {robot index: iteration of its scripted hazard}."""
    out = {}
    for item in items:
        name, _, it = item.partition(":")
        idx = int(name[5:]) - 1 if name.startswith("robot") and name[5:].isdigit() else -1
        if not (0 <= idx < n and it.isdigit()):
            raise ValueError(f"expected 'robotN:ITERATION' with N in 1..{n}, got {item!r}")
        out[idx] = int(it)
    return out


def read_parameters(node: Node) -> dict:
    """Declare and read every parameter; `map` comes back as the loaded MapSpec and
    `stuck_at` as {robot index: iteration}."""
    for name, default, text in PARAMETERS:
        node.declare_parameter(name, default, param_descriptor(description=text))
    for name, kind, text in WORLD_SETTINGS:      # the map's world settings, by their MapSpec names
        node.declare_parameter(name, kind(0), param_descriptor(description=f"{text}; 0 = the map's"))
    p = {name: typed_param(node, name, list if isinstance(default, list) else type(default))
         for name, default, _ in PARAMETERS}
    where = f"{node.get_name()}: parameter"
    try:
        p["map"] = load_map(p["map"])
    except MapError as e:
        raise SystemExit(f"{where} map: {e}") from None
    try:
        p["map"] = with_settings(p["map"], {name: typed_param(node, name, kind) for name, kind, _ in WORLD_SETTINGS})
    except MapError as e:
        raise SystemExit(f"{where} {e}") from None
    try:
        p["camera_model_name"] = p["camera_model"] or "ideal"
        p["camera_model"] = preset(p["camera_model"])
    except ValueError as e:
        raise SystemExit(f"{where} camera_model: {e}") from None
    if p["trials"] < 0:
        raise SystemExit(f"{where} trials must be >= 0, got {p['trials']}")
    if p["first_trial"] and not (0 < p["first_trial"] < p["trials"] and p["checkpoint_dir"]):
        raise SystemExit(f"{where} first_trial {p['first_trial']}: needs trials > first_trial (got {p['trials']}) "
                         f"and a checkpoint_dir to resume from")
    if not 1 <= p["robots"] <= 50:
        raise SystemExit(f"{where} robots must be in 1..50, got {p['robots']}")
    for name, allowed in (("mode", MODES), ("enemy", ENEMIES), ("perception", PERCEPTIONS)):
        if p[name] not in allowed:
            raise SystemExit(f"{where} {name} must be one of {', '.join(allowed)}, got {p[name]!r}")
    for name in ("rate_hz", "lockstep_timeout", "resend", "cmd_vel_timeout", "startup_timeout"):
        if not (math.isfinite(p[name]) and p[name] > 0):
            raise SystemExit(f"{where} {name} must be a positive number, got {p[name]!r}")
    if not (math.isfinite(p["settle"]) and 0.0 <= p["settle"] <= 60.0):
        raise SystemExit(f"{where} settle must be a number of seconds in [0, 60], got {p['settle']!r}")
    try:
        p["stuck_at"] = parse_stuck_at([str(x) for x in p["stuck_at"] if x], p["robots"])
    except ValueError as e:
        raise SystemExit(f"{where} stuck_at: {e}") from None
    return p
