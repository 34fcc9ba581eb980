"""The engine's version of a map: a digest of what the engine *does* there, not of its text.

Every run row carries it and the resume key includes it, so a resumed protocol reruns what
an engine change moved and keeps what it did not. It is computed by the behaviour probe:
a handful of short tasks on the map (fixed, hand-coded and learning teams, training and
greedy evaluation, both sensors, another enemy, other learning rates and reward), each
run with the protocol's own `run_task`, and a SHA-256 over their rows and final states.
A change that keeps every probe bit for bit (a rename, a new layout table, a faster
kernel) keeps the version, and the committed results stay current; a change of the
rules on one map (say the lab's) marks just that map's rows stale.

The probe is a sample: a change whose effect never shows within its runs would go
unseen; it covers every rule the protocol uses within 20,000 iterations of each map
(enemy attacks, hazards, repairs, markers, deliveries, training). Versions are cached per
source hash (the robot core, the world package, maps, experiments/protocol/task.py and this
file) in ENGINE_VERSIONS, so the probe runs once per machine and source.
"""
from __future__ import annotations

import functools
import hashlib
import json
import os
from pathlib import Path

import numpy as np

PROBE_SEED = 11
PROBE_ITERATIONS = 20000
PROBE_WORLDS = 3
_UNSTABLE = ("wall_s", "engine_version")      # row fields that are not behaviour
_memo: dict[str, str] = {}


def _cache_file() -> Path:
    base = os.environ.get("ROLESWITCH_CACHE_DIR") or os.path.dirname(
        os.environ.get("NUMBA_CACHE_DIR") or str(Path.home() / ".cache" / "roleswitch-numba"))
    return Path(base) / "engine_versions.json"


@functools.cache
def source_hash() -> str:
    """16 hex digits over every source that can change a run's numbers, as this process
    loaded them (hashed at first use, once: a source edited while a run goes on is not
    what that run runs)."""
    from roleswitch_robot.core import jit as core_jit
    pkg = Path(__file__).resolve().parents[2]
    return hashlib.sha256((core_jit.source_hash(Path(core_jit.__file__).parent, pkg / "world",
                                                pkg / "experiments" / "protocol" / "task.py",
                                                pkg / "experiments" / "protocol" / "choices.py",
                                                __file__)
                           + core_jit.source_hash(pkg / "maps", pattern="*.yaml")).encode()).hexdigest()[:16]


def probe_tasks(map_name: str, choice: tuple | None = None) -> list:
    from roleswitch_sim.experiments.protocol.task import Task
    common = {"experiment": "probe", "map": map_name, "seed": PROBE_SEED, "trials": PROBE_WORLDS,
              "max_iterations": PROBE_ITERATIONS}
    if choice is not None:       # a tree from before choices were task fields has no such field
        common["choice"] = choice
    return [Task(team="het_3_1_2", team_size=6, **common),
            Task(team="homogeneous", team_size=6, **common),
            Task(team="qlearn", team_size=6, training_trials=2, **common),
            Task(team="qlearn", team_size=2, training_trials=2, sensor="camera", reward_fn="R1", learning_rate=0.3,
                 exploration_rate=0.3, exploration_decay=0.9, learning_rate_decay=0.95, **common),
            Task(team="het_2_2_2", team_size=6, enemy_speed=0.75, enemy_seen_range=10.0, **common)]


def probe(map_name: str, choice: tuple | None = None) -> str:
    """12 hex digits over the probe's rows and final states on `map_name` under `choice`.
    Only Task, run_task and the state arrays are used, so this file also probes an older
    tree (`python version.py --maps ...` with that tree's packages on PYTHONPATH)."""
    return _digest_of(probe_tasks(map_name, choice))


def _digest_of(tasks: list) -> str:
    """12 hex digits over the tasks' rows (without the fields that are not behaviour) and
    final states, each run with the protocol's run_task (which stamps no version: the
    runner does, so a probe never asks for the version it computes)."""
    from roleswitch_sim.experiments.protocol.task import run_task
    h = hashlib.sha256()
    for task in tasks:
        rows, worlds = run_task(task, return_worlds=True)
        for row in rows:
            h.update(json.dumps({k: v for k, v in row.items() if k not in _UNSTABLE}, sort_keys=True).encode())
        h.update(worlds.digest().encode())
    return h.hexdigest()[:12]


def engine_version(map_name: str, choice: tuple | None = None) -> str:
    """The behaviour version of the engine on `map_name` (a shipped map's name or a map
    file), from the cache when this source was probed before on this machine."""
    return _cached(_version_key(map_name, choice), lambda: probe(map_name, choice))


def _version_key(map_name: str, choice: tuple | None) -> str:
    """The cache key; a choice that changes nothing of a shipped map has ours (choices.changes)."""
    from ...world.maps import MAP_NAMES
    from ..protocol import choices
    if choice is not None and map_name in MAP_NAMES and not choices.changes(choice, map_name):
        choice = None
    return f"{source_hash()}|{_map_key(map_name)}" + ("" if choice is None else f"|{choice[0]}={choice[1]}")


def _probe_in_worker(map_name: str, choice: tuple | None) -> str:
    import numba
    numba.set_num_threads(1)         # the pool gives the parallelism; the probe's result does not depend on it
    return probe(map_name, choice)


def engine_versions(pairs: list[tuple[str, tuple | None]], workers: int = 2) -> dict:
    """engine_version for each (map, choice) pair, probing the ones not cached on `workers`
    processes at once (the probes of 80 pairs take minutes on one core); {pair: version}."""
    keys = {p: _version_key(*p) for p in dict.fromkeys(pairs)}
    cached = _read_cache()
    todo = {k: p for p, k in keys.items() if k not in _memo and k not in cached}   # one pair per key
    if todo and workers > 1:
        from ..protocol.pool import LocalPool, ensure_engine
        ensure_engine(lambda _msg: None)
        with LocalPool(min(workers, len(todo))) as pool:
            found = dict(zip(todo, pool.map(_probe_in_worker, *zip(*todo.values()))))
        _write_cache(found)
    return {p: _cached(k, lambda p=p: probe(*p)) for p, k in keys.items()}


# ---------------------------------------------------------------- the camera's version
VISION_PROBE_MAPS = ("lab", "map1")
VISION_PROBE_SAMPLES = 30          # every 50 iterations: the lab's enemy comes out after 600
CAMERA_PROBE_MODELS = {"ideal": "", "real_camera": "real_camera"}   # a camera's name -> its camera_model preset
ALIASES_FILE = Path(__file__).with_name("version_aliases.json")


@functools.cache
def vision_source_hash() -> str:
    """16 hex digits over the camera's sources (renderer, camera model, detector, palette),
    hashed once per process as source_hash is."""
    import roleswitch_robot.vision as robot_vision
    from roleswitch_robot.core import jit as core_jit
    pkg = Path(__file__).resolve().parents[2]
    return hashlib.sha256((core_jit.source_hash(Path(robot_vision.__file__).parent, pkg / "vision", __file__)
                           + core_jit.source_hash(robot_vision.DEFAULT_PALETTE)).encode()).hexdigest()[:16]


def vision_probe(samples: int = VISION_PROBE_SAMPLES, model: str = "ideal",
                 maps: tuple[str, ...] = VISION_PROBE_MAPS) -> str:
    """12 hex digits over what the graph's camera path does through camera `model`
    (CAMERA_PROBE_MODELS): world_sim's renderer (its default camera and noise, the model's
    degradations), then blob_detector's BarcodeDetector and its blobs, for the robots of a
    run every 50 iterations on `maps` (the lab and map 1: enemy, mines, markers, dead
    robots, near and far), over the images' bytes and the blobs."""
    from roleswitch_robot.core.teams import parse_team
    from roleswitch_robot.vision import BarcodeDetector, Camera, detections_to_blobs, load_palette
    from roleswitch_sim.vision.camera_model import preset
    from roleswitch_sim.vision.render import SENSOR_NOISE, Effects, Renderer, render_robot_view
    from roleswitch_sim.world.maps import load_map
    from roleswitch_sim.world.state import Worlds
    palette, camera = load_palette(), Camera()
    detector = BarcodeDetector(palette, read_cut_ends=True)      # as blob_detector reads
    renderer = Renderer(palette, camera, Effects(noise_sigma=SENSOR_NOISE, seed=PROBE_SEED),
                        preset(CAMERA_PROBE_MODELS[model]))
    h = hashlib.sha256()
    for map_name in maps:
        spec = load_map(map_name)
        # the scenes are a fixed sample of what a camera meets: robots of the map's `robot:`
        # section with a visited map blind to the arena (as when the probe was written), so
        # that a change of how the robots explore (the searching-stall fix) is not read as
        # a change of the camera path
        robots = spec.robot_params(visited_map="literal")
        w = Worlds(spec, parse_team("homogeneous" if map_name == "lab" else "het_3_1_2",
                                    2 if map_name == "lab" else 6),
                   1, seed=PROBE_SEED, fov=camera.hfov, max_iterations=PROBE_ITERATIONS, params=robots)
        for _ in range(samples):
            w.step(50)
            for i in range(w.N):
                img = render_robot_view(renderer, w, 0, i)
                h.update(np.ascontiguousarray(img).tobytes())
                h.update(repr(detections_to_blobs(detector.detect(img, camera))).encode())
    return h.hexdigest()[:12]


def vision_version(model: str, map_name: str | None = None) -> str:
    """The behaviour version of the camera path through camera `model` (vision_probe) on
    every probed map, or on `map_name`'s scenes alone (kind "vision:<map>"), cached per
    vision source as engine_version is per engine source: a camera condition's rows are
    kept only for the vision they were measured with on their map, a refactor that renders
    and detects the same keeps them, and a change seen through one camera, or on another
    map's scenes (far poles of map 1), keeps the other rows. Named as rows name it
    (camera_name)."""
    kind = "vision" if map_name is None else f"vision:{map_name}"
    return camera_name(kind, model, _raw(kind, model))


def _probe_maps(kind: str) -> tuple[str, ...]:
    """The maps a vision kind probes: "vision" every one, "vision:<map>" that map's."""
    if kind == "vision":
        return VISION_PROBE_MAPS
    map_name = kind.split(":", 1)[1]
    if map_name not in VISION_PROBE_MAPS:
        raise ValueError(f"no vision probe of map {map_name!r}; probed: {', '.join(VISION_PROBE_MAPS)}")
    return (map_name,)


def sensor_probe(model: str) -> str:
    """12 hex digits over what the engine does with the camera sensor of camera `model`
    (its limits in camera_sensor.yaml, its code, the palette's codes): a learning pair on
    the lab and the hand-coded team on map 1, each run with the protocol's run_task, over
    their rows and final states."""
    from roleswitch_sim.experiments.protocol.task import CAMERA_SENSOR_MODELS, Task
    sensor = next(name for name, m in CAMERA_SENSOR_MODELS.items() if m == model)
    common = {"experiment": "probe", "seed": PROBE_SEED, "max_iterations": PROBE_ITERATIONS, "sensor": sensor}
    return _digest_of([Task(map="lab", team="qlearn", team_size=2, trials=2, training_trials=2, **common),
                       Task(map="map1", team="het_3_1_2", team_size=6, trials=2, **common)])


def sensor_version(model: str) -> str:
    """The behaviour version of the engine's camera sensor of camera `model` (sensor_probe),
    cached per engine source and the model's limits: what a camera twin's row, a policy
    trained with the sensor and the training's resume key are made with. Named as rows
    name it (camera_name)."""
    return camera_name("sensor", model, _raw("sensor", model))


def _raw(kind: str, model: str) -> str:
    """Today's behaviour version of `model`'s camera path ("vision", or "vision:<map>" on
    that map's scenes) or camera sensor ("sensor"), probed once per source (and, for the
    sensor, per limits) on this machine."""
    if model not in CAMERA_PROBE_MODELS:
        raise ValueError(f"unknown camera {model!r}; expected one of: {', '.join(CAMERA_PROBE_MODELS)}")
    if kind == "vision" or kind.startswith("vision:"):
        maps = _probe_maps(kind)
        return _cached(f"{kind}|{model}|{vision_source_hash()}|{source_hash()}",
                       lambda: vision_probe(model=model, maps=maps))
    from ...world.camera_sensor import load_limits
    limits = json.dumps(load_limits().get(model), sort_keys=True)
    return _cached(f"sensor|{model}|{source_hash()}|{limits}", lambda: sensor_probe(model))


# ------------------------------------------------ names that older trees gave a version
def camera_names(kind: str, model: str, version: str) -> list[str]:
    """Every name a row of this behaviour may carry: the names that older trees, which
    versioned both cameras at once, gave where they behaved so through `model` (recorded
    in ALIASES_FILE by probing each such tree through each camera), sorted, then `version`."""
    aliases = _aliases().get(kind, {})
    return sorted(old for old, per_model in aliases.items() if per_model.get(model) == version) + [version]


def camera_name(kind: str, model: str, version: str) -> str:
    """The name rows, policies and resume keys carry: the first of camera_names (an older
    tree's name when one is recorded for this behaviour), so that a change seen through one
    camera keeps the other camera's names."""
    return camera_names(kind, model, version)[0]


def same_camera(kind: str, model: str, name: str | None) -> bool:
    """A row's recorded name (its vision_version or sensor_version) is of today's behaviour
    through `model`."""
    return name in camera_names(kind, model, _raw(kind, model))


@functools.cache
def _aliases() -> dict:
    try:
        return json.loads(ALIASES_FILE.read_text()).get("aliases", {})
    except FileNotFoundError:
        return {}


def _cached(key: str, compute) -> str:
    if key in _memo:
        return _memo[key]
    cached = _read_cache()
    if key not in cached:
        cached = _write_cache({key: compute()})
    _memo[key] = cached[key]
    return _memo[key]


def _read_cache() -> dict:
    try:
        return json.loads(_cache_file().read_text())
    except (OSError, ValueError):
        return {}


def _write_cache(new: dict) -> dict:
    """Add `new` to the cache file (written to a temp file, then renamed); the whole cache."""
    path = _cache_file()
    cached = dict(_read_cache(), **new)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(cached, indent=1, sort_keys=True))
    os.replace(tmp, path)
    return cached


def _map_key(map_name: str) -> str:
    """A shipped map by name; a map file by its bytes (an edited file is another map)."""
    p = Path(map_name)
    if p.suffix in (".yaml", ".yml") and p.is_file():
        return hashlib.sha256(p.read_bytes()).hexdigest()[:16]
    return map_name


def _tree_env(tree: str | Path) -> tuple[Path, dict]:
    src = Path(tree).resolve() / "ros_ws" / "src"
    if not (src / "roleswitch_sim" / "roleswitch_sim").is_dir():
        raise ValueError(f"{tree}: not a roleswitch checkout (no ros_ws/src/roleswitch_sim)")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(str(src / p) for p in ("roleswitch_robot", "roleswitch_sim")),
               NUMBA_CACHE_DIR=os.path.join(os.path.dirname(_cache_file()), "numba_probe_trees"))
    return src, env


def _in_tree(tree: str | Path, args: list[str]) -> list[list[str]]:
    """This file run with `args` against another checkout's packages, in a subprocess: its
    output's lines, split."""
    import subprocess
    import sys
    src, env = _tree_env(tree)
    # -P: the script's folder is not first on sys.path, so none of its modules shadows the standard library's
    out = subprocess.run([sys.executable, "-P", __file__, *args], env=env, capture_output=True, text=True, cwd=str(src),
                         check=False)
    if out.returncode != 0:
        raise RuntimeError(f"probing {tree} failed:\n{out.stderr[-2000:]}")
    return [line.split() for line in out.stdout.splitlines() if line.strip()]


def probe_tree(tree: str | Path, maps: list[str]) -> dict[str, str]:
    """The probe of another checkout (e.g. the commit a results file was run with): this
    file run against that tree's packages, in a subprocess; {map: version}."""
    return dict(_in_tree(tree, ["--maps", ",".join(maps)]))


if __name__ == "__main__":       # the probe of whatever tree is on PYTHONPATH (probe_tree)
    import argparse
    ap = argparse.ArgumentParser(description="print each map's behaviour probe, of the tree on PYTHONPATH")
    ap.add_argument("--maps", required=True, help="comma-separated map names")
    for name in ap.parse_args().maps.split(","):
        print(name, probe(name), flush=True)
