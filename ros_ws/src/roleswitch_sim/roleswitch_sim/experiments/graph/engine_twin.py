"""The engine's twin of a node-graph run, and where two runs part.

`scripts/sim.sh --map M --robots N --seed S --controller C [--policy DIR] [--learning L]
--mode lockstep --perception geometric` runs, on the node graph, world 0 of seed S with
the map's robots. `twin_worlds` builds that world in the engine as the graph's robots
see it — the camera's field of view, avoidance from the 16 sonars (the behaviour node
reads world_sim's sonar clouds), the same controllers, tables and parameters — and
`run_twin` steps it, recording the world state after every iteration (world.run_trace). The
two traces must be equal row by row; `compare` says where they are not.

    python -m roleswitch_sim.experiments.graph.engine_twin engine --map lab --robots 2 --seed 1 \\
        --policy policies --learning false --out engine.npz
    python -m roleswitch_sim.experiments.graph.engine_twin compare engine.npz sim_out/trace.npz
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from roleswitch_robot.core.params import RobotParams
from roleswitch_robot.core.policy import PolicyError, load_policy
from roleswitch_robot.core.roles import ROLES
from roleswitch_robot.core.teams import Team, fixed_team, homogeneous_team, qlearn_team
from roleswitch_robot.vision import Camera

from ...world.camera_sensor import camera_sensor
from ...world.maps import MapError, load_map
from ...world.run_trace import RunDigest, Trace, TraceError, first_divergence
from ...world.state import Worlds

CONTROLLERS = ("qlearn", "handcoded", "fixed")
CAMERA_HFOV = Camera().hfov      # world_sim's default camera_hfov


def team_of(controller: str, robots: int) -> Team:
    if controller == "qlearn":
        return qlearn_team(robots)
    if controller == "handcoded":
        return homogeneous_team(robots)
    if controller == "fixed":
        return fixed_team(robots, 0, 0)
    raise ValueError(f"controller must be one of {', '.join(CONTROLLERS)}, got {controller!r}")


def policy_file(policy: str, map_name: str, i: int) -> Path:
    """sim.sh's rule: DIR/<map>_robot<N>.yaml, or PREFIX_robot<N>.yaml."""
    p = Path(policy)
    return p / f"{map_name}_robot{i + 1}.yaml" if p.is_dir() else Path(f"{policy}_robot{i + 1}.yaml")


def twin_worlds(map_name: str, robots: int, seed: int, controller: str = "qlearn", policy: str | None = None,
                learning: bool = True, max_iterations: int = 1_000_000, hfov: float = CAMERA_HFOV,
                params: RobotParams | None = None, worlds: int = 1, world_ids: list[int] | None = None,
                camera_model: str | None = None) -> Worlds:
    """World 0 of `seed` with the graph's robots (see the module doc); worlds > 1: worlds
    0..worlds-1 of `seed` at once (each the same world it is alone), or `world_ids`.
    params: the robots' parameters (default: the map's robot, as sim.sh gives the nodes);
    camera_model: the robots sense with the engine's camera sensor for that camera model
    (sim.sh --perception camera_sensor --camera-model NAME; '' or 'ideal' the ideal one)."""
    spec = load_map(map_name)
    p = (params or spec.robot_params()).replace(learning=1.0 if learning else 0.0)
    worlds = worlds if world_ids is None else len(world_ids)
    w = Worlds(spec, team_of(controller, robots), worlds, seed=seed, params=p, max_iterations=max_iterations,
               fov=hfov, sonar_percept=True, world_ids=world_ids,
               camera_sensor=None if camera_model is None else camera_sensor(camera_model or "ideal",
                                                                             Camera(hfov=hfov)))
    if policy and controller == "qlearn":
        for i in range(robots):
            f = policy_file(policy, spec.name, i)
            if f.exists():                  # sim.sh: no file for robot N -> a fresh table
                for b in range(worlds):
                    w.set_q_table(b, i, load_policy(f)[0])
    return w


def run_twin(w: Worlds, trace: Trace | None = None, digest: RunDigest | None = None) -> str:
    """Step world 0 to its end one iteration at a time; returns the run's state digest (the
    one world_sim's summary.json gives; `digest`: go on with an earlier run's)."""
    digest = digest if digest is not None else RunDigest()
    while not w.done[0]:
        w.step(1)
        if trace is not None:
            digest.add(trace.record(w, 0))
        else:
            digest.add_world(w)
    return digest.hexdigest()


def train_twin(w: Worlds, trials: int, trace: Trace | None = None) -> tuple[str, list[int]]:
    """The engine's training of world 0, as `sim.sh --trials T` runs it on the graph (and as
    experiments.task trains): trial t in episode t + 1, the tables kept, the rates decayed
    per trial. Returns the state digest over every trial and each trial's result."""
    digest = RunDigest()
    results = []
    for t in range(trials):
        w.reset(trial=t, episode=t + 1)
        run_twin(w, trace, digest)
        results.append(int(w.result[0]))
    return digest.hexdigest(), results


def _engine(a: argparse.Namespace) -> int:
    try:
        w = twin_worlds(a.map, a.robots, a.seed, a.controller, a.policy, a.learning == "true", a.max_iterations,
                        math.radians(a.camera_hfov), camera_model=a.camera_sensor)
    except (MapError, PolicyError, ValueError) as e:
        print(f"twin: {e}", file=sys.stderr)
        return 2
    trace = Trace.new(map=w.spec.name, robots=w.N, seed=a.seed, source="engine", controller=a.controller)
    if a.trials:
        digest, results = train_twin(w, a.trials, trace)
        print(f"engine: training of {a.trials} trials: iterations (the paper's metric) {results}")
    else:
        digest = run_twin(w, trace)
    if a.out:
        trace.save(a.out)
    shares = w.role_time(0) / w.role_time(0).sum(axis=1, keepdims=True).clip(min=1)
    print(f"engine: {w.spec.name}, {w.N} robots, seed {a.seed}: {w.end_reason(0)} after {int(w.iteration[0])} "
          f"iterations, {w.counters(0)['mines_delivered']}/{w.n_mines} mines, state_digest {digest}")
    for i, row in enumerate(shares):
        print(f"  robot{i + 1}: " + ", ".join(f"{ROLES[j]} {100 * v:.0f} %" for j, v in enumerate(row)))
    return 0


def load_trace(path: str | Path) -> Trace:
    """Trace.load, with a torn or foreign file said as a TraceError naming it."""
    import zipfile
    try:
        return Trace.load(path)
    except (zipfile.BadZipFile, EOFError, KeyError) as e:
        raise TraceError(f"{path}: not a readable trace (torn or not a .npz): {e}") from None


def _compare(a: argparse.Namespace) -> int:
    try:
        ta, tb = load_trace(a.a), load_trace(a.b)
    except TraceError as e:
        print(f"twin: {e}", file=sys.stderr)
        return 2
    d = first_divergence(ta, tb)
    if d is None:
        print(f"equal: {len(ta)} iterations, bit for bit ({a.a} = {a.b})")
        return 0
    print(f"{a.a} and {a.b} {d}")
    return 1


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="twin", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    e = sub.add_parser("engine", help="run the engine's twin of a sim.sh run and write its trace")
    e.add_argument("--map", default="lab")
    e.add_argument("--robots", type=int, default=2)
    e.add_argument("--seed", type=int, default=1)
    e.add_argument("--controller", choices=CONTROLLERS, default="qlearn")
    e.add_argument("--policy", default=None, help="as sim.sh's --policy (DIR or FILE_PREFIX)")
    e.add_argument("--learning", choices=("true", "false"), default="true")
    e.add_argument("--max-iterations", type=int, default=1_000_000)
    e.add_argument("--trials", type=int, default=0, help="as sim.sh --trials: train T trials (episodes 1..T)")
    e.add_argument("--camera-hfov", type=float, default=math.degrees(CAMERA_HFOV), help="[deg] world_sim's")
    e.add_argument("--camera-sensor", default=None, metavar="MODEL",
                   help="as sim.sh --perception camera_sensor --camera-model MODEL (ideal, real_camera)")
    e.add_argument("--out", default="", help="trace file (.npz)")
    c = sub.add_parser("compare", help="where two traces part (exit 1), or that they are equal (exit 0)")
    c.add_argument("a")
    c.add_argument("b")
    a = ap.parse_args(argv)
    return _engine(a) if a.cmd == "engine" else _compare(a)


if __name__ == "__main__":
    sys.exit(main())
