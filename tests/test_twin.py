"""One robot, two worlds: the node graph in lockstep with geometric perception
runs the engine's robot bit for bit. Unit tests of the exact channels between them (no ROS
needed for most), of the traces and the first-divergence tool, and of the parameters a
graph robot really gets; the rclpy tests run sim.sh against the engine's twin."""
from __future__ import annotations

import json
import math
import os
import random
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from conftest import ROOT, requires_ros

ROBOT_YAML = ROOT / "ros_ws" / "src" / "roleswitch_robot" / "roleswitch_robot" / "config" / "robot.yaml"
POLICIES = ROOT / "policies"


# ------------------------------------------------------------------ exact channels (no ROS)
def test_a_pose_quaternion_decodes_to_the_worlds_heading_bit_for_bit():
    from roleswitch_robot.ros.convert import exact_yaw_quaternion, yaw_of_quaternion
    rnd = random.Random(5)
    headings = [rnd.uniform(-math.pi, math.pi) for _ in range(20000)]
    headings += [s * m * rnd.random() for s in (1, -1) for m in (1e-3, 1e-9, 1e-300) for _ in range(500)]
    headings += [s * (math.pi / 2 + rnd.uniform(-1e-6, 1e-6)) for s in (1, -1) for _ in range(500)]
    headings += [-math.pi, 0.0, -0.0, math.nextafter(math.pi, 0), math.pi / 2, -math.pi / 2]
    for th in headings:
        x, y, z, w = exact_yaw_quaternion(th)
        assert yaw_of_quaternion(x, y, z, w) == th, th
        assert abs(z * z + w * w - 1.0) < 1e-15
    # another driver's quaternions: the same rotation as (-z, -w), and a tilted one
    assert yaw_of_quaternion(0.0, 0.0, -math.sin(0.3), -math.cos(0.3)) == pytest.approx(0.6, abs=1e-15)
    q = (math.sin(0.1) * 0.0 + 0.01, 0.02, math.sin(0.35), math.cos(0.35))
    n = math.sqrt(sum(v * v for v in q))
    assert yaw_of_quaternion(*(v / n for v in q)) == pytest.approx(0.7, abs=0.05)


def test_sonar_points_read_back_as_the_engine_reads_them():
    """The engine's sonar-percept robot and behaviour's cloud reading take the same echo
    from a float32 point, whoever calls (numba inlined, or Python)."""
    import numba

    from roleswitch_robot.core.sonar import echo_of_point, sonar_point, sonar_points

    @numba.njit
    def inlined(a, r, rad):
        x, y = sonar_point(a, r, rad)
        return echo_of_point(x, y, rad, 5.0)

    rnd = np.random.default_rng(3)
    angles, readings = rnd.uniform(-np.pi, np.pi, 200), rnd.uniform(0.0, 5.0, 200)
    readings[:5] = 5.0                        # max range: no echo
    out = np.empty((200, 2))
    sonar_points(angles, readings, 0.25, out)
    assert np.array_equal(out, out.astype(np.float32).astype(np.float64))     # float32 values
    for j in range(200):
        x32, y32 = np.float32(out[j, 0]), np.float32(out[j, 1])
        assert echo_of_point(float(x32), float(y32), 0.25, 5.0) == inlined(angles[j], readings[j], 0.25)
        echo, bearing, dist = inlined(angles[j], readings[j], 0.25)
        assert echo == (j >= 5)
        if echo:
            assert abs(dist - readings[j]) < 1e-6 and abs(math.remainder(bearing - angles[j], 2 * math.pi)) < 1e-6


def test_streams_of_the_nodes_are_the_engines():
    """role_selector's streams and behaviour's wander stream are the engine's streams of
    that robot in world 0; behaviour starts past the 144 draws of the initial table."""
    from roleswitch_robot.core import qlearner as ql
    from roleswitch_robot.core import rng
    from roleswitch_robot.core.params import RobotParams
    from roleswitch_robot.core.teams import qlearn_team
    from roleswitch_sim.world.maps import load_map
    from roleswitch_sim.world.state import Worlds

    w = Worlds(load_map("lab"), qlearn_team(3), 1, seed=7)
    for i in range(3):
        st = rng.stream_states(7, [rng.robot_key(0, i), rng.learner_key(0, i)])
        q = np.zeros((48, 3))
        ql.init_q(q, RobotParams().array(), st, 0)
        assert np.array_equal(q, w.Q[0, i])
        assert st[0] == w.S[0, 1 + i] and st[1] == w.S[0, 1 + 2 * 3 + i]
        fresh = rng.stream_states(7, [rng.robot_key(0, i)])
        rng.skip(fresh, 0, 48 * 3)
        assert fresh[0] == w.S[0, 1 + i]


def test_geometric_blobs_fold_to_the_engines_percept():
    """world_sim's geometric blobs and sonar clouds, read as trigger_node and behaviour
    read them, give every robot the percept the engine's robot computes (map 1: obstacles,
    occlusion, six robots), iteration after iteration."""
    pytest.importorskip("roleswitch_msgs.msg")
    from roleswitch_robot.core.percept import add_obstacle, fold_blobs, new_percept
    from roleswitch_robot.ros.convert import blob_rows, cloud_to_echoes, sonar_to_cloud, stamp_of
    from roleswitch_robot.vision import Camera
    from roleswitch_sim.experiments.graph.engine_twin import twin_worlds
    from roleswitch_sim.nodes.world_messages import geometric_blobs

    w = twin_worlds("map1", 6, 4, "handcoded")
    prm = w.params[0, 0]
    compared = 0
    for k in range(150):
        expect = []
        for i in range(w.N):
            p = new_percept()
            fold_blobs(p, blob_rows(geometric_blobs(w, 0, i, stamp_of(0.0), "camera", Camera())), prm)
            cloud = sonar_to_cloud(w.sonar(0)[i], w.sonar_angles, w.robot_radius, stamp_of(0.0), "sonar")
            for bearing, dist in cloud_to_echoes(cloud, 0.25, 5.0):
                add_obstacle(p, bearing, dist, prm)
            expect.append(p)
        w.step(1)                     # w.P: the percepts of the iteration just stepped
        for i in range(w.N):
            if w.alive(0)[i]:
                assert np.array_equal(w.P[0, i], expect[i]), (k, i, np.flatnonzero(w.P[0, i] != expect[i]))
                compared += 1
        w.step(9)
    assert compared > 500


# ------------------------------------------------------------------ traces and where runs part
def test_first_divergence_names_the_iteration_robot_and_field_where_runs_part(tmp_path):
    from roleswitch_sim.experiments.graph.engine_twin import load_trace, run_twin, twin_worlds
    from roleswitch_sim.world.run_trace import Trace, TraceError, first_divergence

    def run(tweak=None):
        w = twin_worlds("lab", 2, 3, "qlearn", learning=False, max_iterations=600)
        if tweak:
            tweak(w)
        t = Trace.new(source="test")
        digest = run_twin(w, t)
        return t, digest

    a, da = run()
    b, db = run()
    assert first_divergence(a, b) is None and da == db and len(a) == 600

    def other_start_role(w):          # robot 2 starts as SOLDIER: it drives differently at once
        from roleswitch_robot.core.layout import R_ROLE
        q = w.Q[0, 1].copy()
        q[:, 1] += 10.0               # its table now prefers SOLDIER everywhere
        w.set_q_table(0, 1, q)
        assert w.R[0, 1, R_ROLE] == 0
    c, dc = run(other_start_role)
    d = first_divergence(a, c)
    assert d is not None and dc != da
    assert d.part == "robots" and d.index == 1 and d.field in ("role", "v", "omega", "x", "y", "heading"), d
    assert d.iteration == 1, d         # the first decision already differs
    assert "robot2" in str(d) and "after iteration 1" in str(d)
    # the CLI on files: exit 0 when equal, 1 with the place when not, 2 on a bad file
    a.save(tmp_path / "a.npz")
    b.save(tmp_path / "b.npz")
    c.save(tmp_path / "c.npz")
    cli = [sys.executable, "-m", "roleswitch_sim.experiments.graph.engine_twin", "compare"]
    r = subprocess.run([*cli, str(tmp_path / "a.npz"), str(tmp_path / "b.npz")], capture_output=True, text=True)
    assert r.returncode == 0 and "equal: 600 iterations" in r.stdout, r.stdout + r.stderr
    r = subprocess.run([*cli, str(tmp_path / "a.npz"), str(tmp_path / "c.npz")], capture_output=True, text=True)
    assert r.returncode == 1 and "robot2" in r.stdout and "after iteration 1" in r.stdout, r.stdout + r.stderr
    torn = tmp_path / "torn.npz"
    torn.write_bytes((tmp_path / "a.npz").read_bytes()[:500])
    with pytest.raises(TraceError, match="torn.npz"):
        load_trace(torn)
    r = subprocess.run([*cli, str(tmp_path / "a.npz"), str(torn)], capture_output=True, text=True)
    assert r.returncode == 2 and "torn.npz" in r.stderr
    # a shorter run parts where it ends
    short = Trace({k: v[:100] for k, v in a.rows.items()}, {})
    d = first_divergence(a, short)
    assert d is not None and d.iteration == 101 and "one run ended" in d.field


# ------------------------------------------------------------------ the parameters a robot gets
def test_map_robot_parameters_reach_engine_and_params_file(tmp_path):
    from roleswitch_sim.nodes.robot_params import main as robot_params_main
    from roleswitch_sim.world.maps import MapError, load_map, parse_map

    lab = load_map("lab").robot_params()
    assert lab.mine_range == 6.0 and lab.use_markers == 0.0
    assert load_map("map1").robot_params().use_markers == 1.0
    out = tmp_path / "p.yaml"
    assert robot_params_main(["--map", "lab", "--out", str(out)]) == 0
    params = yaml.safe_load(out.read_text())["/**"]["ros__parameters"]
    assert params["mine_range"] == 6.0 and params["use_markers"] == 0.0 and "learning" not in params
    doc = yaml.safe_load((ROOT / "ros_ws/src/roleswitch_sim/roleswitch_sim/maps/lab.yaml").read_text())
    for robot, match in (({"mine_rang": 3.0}, "robot.mine_rang.*unknown robot parameter"),
                         ({"mine_range": "far"}, "robot.mine_range.*expected a number"),
                         ({"use_markers": 0.5}, "use_markers must be 0 or 1"),
                         ("all", "field 'robot'.*expected dict")):
        with pytest.raises(MapError, match=match):
            parse_map(doc | {"robot": robot}, "bad_lab.yaml")


def test_the_shipped_params_file_never_overrides_the_command_line():
    """The cause of a gap between graph and engine: under a node section of robot.yaml, ROS 2
    let the file's `policy: ""` and `learning: true` win over sim.sh's and robot.sh's
    `-p policy:=... -p learning:=false`, so every robot ran a fresh random table, learning.
    Every key of the shipped file is now under `/**:`."""
    doc = yaml.safe_load(ROBOT_YAML.read_text())
    assert list(doc) == ["/**"], list(doc)


@requires_ros
def test_role_selector_started_as_the_scripts_start_it_loads_the_policy_frozen(tmp_path):
    code = f"""
import rclpy
from roleswitch_robot.core.params import P_LEARNING
from roleswitch_robot.core.policy import load_policy
from roleswitch_robot.nodes.role_selector import RoleSelector
rclpy.init(args=["--ros-args", "-r", "__ns:=/robot1", "--params-file", "{ROBOT_YAML}", "--params-file", "{tmp_path}/map.yaml",
                 "-p", "policy:={POLICIES}/lab_robot1.yaml", "-p", "learning:=false", "-p", "robot_index:=1"])
n = RoleSelector()
q, _ = load_policy("{POLICIES}/lab_robot1.yaml")
print("RESULT", n.get_parameter("learning").value, (n.q == q).all(), n.params[P_LEARNING])
n.destroy_node(); rclpy.shutdown()
"""
    from roleswitch_sim.nodes.robot_params import main as robot_params_main
    assert robot_params_main(["--map", "lab", "--out", str(tmp_path / "map.yaml")]) == 0
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=os.environ.copy())
    assert "RESULT False True 0.0" in r.stdout, r.stdout + r.stderr


# ------------------------------------------------------------------ the graph is the engine
def stop_sim(proc: subprocess.Popen) -> None:
    """Stop a sim.sh we started as Ctrl-C would (its trap ends every node it started, each
    in its own process group), then SIGKILL by PID whatever of it is left."""
    import signal
    nodes = _descendants(proc.pid)
    proc.send_signal(signal.SIGTERM)
    try:
        proc.wait(15)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
    for pid in nodes:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def run_geometric_sim(out, seed: int, extra: list[str], timeout: float) -> dict:
    """sim.sh on the lab with 2 robots, lockstep, geometric perception, to the run's end,
    writing a trace; its summary.json (the logs when it failed)."""
    cmd = ["bash", str(ROOT / "scripts" / "sim.sh"), "--map", "lab", "--robots", "2", "--seed", str(seed),
           "--mode", "lockstep", "--perception", "geometric", "--lockstep-timeout", "20", "--exit-on-finish",
           "--out", str(out), "--trace", str(out / "trace.npz"), *extra]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        text = proc.communicate(timeout=timeout)[0]
    except subprocess.TimeoutExpired:
        stop_sim(proc)
        text = proc.communicate()[0]
    assert proc.returncode == 0, text + "".join(p.read_text()[-2000:] for p in (out / "logs").glob("*.log"))
    return json.loads((out / "summary.json").read_text())


def run_sim_and_twin(tmp_path, seed: int, sim: list[str], twin: dict, composed: bool = True) -> tuple[dict, str]:
    """sim.sh in lockstep with geometric perception to the run's end, and the engine's
    twin; returns the graph's summary and the comparison's line."""
    from roleswitch_sim.experiments.graph.engine_twin import run_twin, twin_worlds
    from roleswitch_sim.world.run_trace import Trace, first_divergence

    out = tmp_path / f"sim{seed}"
    summary = run_geometric_sim(out, seed, [*(["--composed"] if composed else []), *sim], timeout=400)
    w = twin_worlds("lab", 2, seed, **twin)
    engine = Trace.new()
    digest = run_twin(w, engine)
    d = first_divergence(engine, Trace.load(out / "trace.npz"))
    assert summary["lockstep_timeouts"] == 0, summary
    assert d is None, f"seed {seed}: {d}"
    assert summary["state_digest"] == digest and summary["iterations"] == int(w.iteration[0])
    assert summary["end"] == w.end_reason(0)
    shares = w.role_time(0) / w.role_time(0).sum(axis=1, keepdims=True)
    for i in range(2):     # the same time in each role (the role is part of every row, too)
        assert [summary["role_shares"][f"robot{i + 1}"][r] for r in ("FORAGER", "SOLDIER", "MECHANIC")] == \
            pytest.approx(shares[i].tolist(), abs=1e-4)
    return summary, f"seed {seed}: {summary['end']} after {summary['iterations']} iterations, equal"


@requires_ros
@pytest.mark.parametrize("seed,composed,executor", [(1, False, "single"), (16, True, "single"), (1, True, "events")])
def test_graph_runs_the_engines_robot_the_shipped_pair_frozen(tmp_path, seed, composed, executor):
    """Seed 1: an intercept, cleared in 886 iterations; seed 16: a kill, a repair and an
    intercept, cleared in 1,004 (the events of seed 2's 3,640 iterations, in a quarter).
    With rclpy's EventsExecutor (`--executor events`) the graph is the engine too."""
    s, line = run_sim_and_twin(tmp_path, seed, ["--policy", str(POLICIES), "--learning", "false",
                                                "--executor", executor],
                               {"controller": "qlearn", "policy": str(POLICIES), "learning": False}, composed)
    print(line)


@requires_ros
@pytest.mark.parametrize("seed", [1, 2])
def test_graph_runs_the_engines_robot_learning_from_fresh_tables(tmp_path, seed):
    s, line = run_sim_and_twin(tmp_path, seed, ["--learning", "true", "--max-iterations", "1500"],
                               {"controller": "qlearn", "learning": True, "max_iterations": 1500})
    print(line)


@requires_ros
def test_graph_runs_the_engines_robot_through_the_camera_sensor(tmp_path):
    """world_sim's perception camera_sensor is the engine's camera sensor, bit for bit: the
    shipped pair frozen, the real camera's limits (poles read from 7 m, not 30 m)."""
    s, line = run_sim_and_twin(tmp_path, 3, ["--policy", str(POLICIES), "--learning", "false", "--perception",
                                             "camera_sensor", "--camera-model", "real_camera", "--max-iterations", "2000"],
                               {"controller": "qlearn", "policy": str(POLICIES), "learning": False,
                                "max_iterations": 2000, "camera_model": "real_camera"})
    print(line)


@requires_ros
@pytest.mark.parametrize("seed", [1, 2])
def test_graph_runs_the_engines_robot_homogeneous(tmp_path, seed):
    s, line = run_sim_and_twin(tmp_path, seed, ["--controller", "handcoded"], {"controller": "handcoded"})
    print(line)


def _descendants(root: int, *words: str) -> list[int]:
    """PIDs of the processes under `root` (this test's sim.sh) whose command line has every
    one of `words`."""
    parent, cmd = {}, {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            parent[int(d.name)] = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            cmd[int(d.name)] = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except (OSError, IndexError, ValueError):
            continue

    def under(pid: int) -> bool:
        while pid > 1:
            pid = parent.get(pid, 0)
            if pid == root:
                return True
        return False
    return [pid for pid in cmd if under(pid) and all(w in cmd[pid] for w in words)]


@requires_ros
def test_a_training_killed_mid_trial_resumes_from_its_checkpoint_to_the_same_tables(tmp_path):
    """sim.sh --trials 3 from fresh tables (geometric perception, lockstep) is the engine's
    training of the same world, through a crash: kill -9 of robot 1's role_selector in the
    middle of trial 2 stops the training; the rerun with --resume says where it resumes (a
    torn later checkpoint is named and skipped), runs trials 2 and 3 as the engine's world
    states iteration by iteration, and ends with the engine's tables of an uninterrupted
    training (saved after every trial and at the end)."""
    from roleswitch_robot import checkpoint as ck
    from roleswitch_robot.core.policy import load_policy
    from roleswitch_robot.core.states import FEASIBLE_STATES
    from roleswitch_sim.experiments.graph.engine_twin import train_twin, twin_worlds
    from roleswitch_sim.world.run_trace import Trace, first_divergence

    save, ckpt = tmp_path / "tables", tmp_path / "tables" / "checkpoints"
    cmd = ["bash", str(ROOT / "scripts" / "sim.sh"), "--map", "lab", "--robots", "2", "--seed", "10",
           "--mode", "lockstep", "--perception", "geometric", "--lockstep-timeout", "20", "--exit-on-finish",
           "--learning", "true", "--trials", "3", "--save", str(save), "--max-iterations", "2500"]
    first = subprocess.Popen([*cmd, "--out", str(tmp_path / "a")], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                             text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 300
        while ck.resume_point(ckpt, 2)[0] < 1:
            assert first.poll() is None and time.monotonic() < deadline, "no trial-1 checkpoint"
            time.sleep(0.2)
        victims = _descendants(first.pid, "role_selector", "__ns:=/robot1")
        assert len(victims) == 1, victims
        os.kill(victims[0], 9)
        text = first.communicate(timeout=60)[0]
    finally:
        if first.poll() is None:
            stop_sim(first)
            first.communicate()
    assert first.returncode == 1 and "rerun the same command with --resume" in text, text
    assert ck.resume_point(ckpt, 2)[0] == 1
    torn = ck.trial_dir(ckpt, 2)                           # a later checkpoint a disk tore
    torn.mkdir(exist_ok=True)
    (torn / "world.json").write_text('{"next_trial": 2, "robo')
    out = tmp_path / "b"
    summary = run_geometric_sim(out, 10, ["--learning", "true", "--trials", "3", "--save", str(save),
                                          "--max-iterations", "2500", "--resume"], timeout=600)
    log = (out / "logs" / "world_sim.log").read_text()
    assert "resuming from" in log and "trial 2 of 3" in log, log[-2000:]
    w = twin_worlds("lab", 2, 10, "qlearn", learning=True, max_iterations=2500)   # seed 10: three short trials
    engine = Trace.new()
    _, results = train_twin(w, 3, engine)
    assert [t["result"] for t in summary["trials"]] == results      # the curve: trial 1's row from the checkpoint
    # trials 2 and 3, the resumed run's, are the engine's world states iteration by iteration
    later = Trace({p: rows[results[0]:] for p, rows in engine.rows.items()}, engine.meta)
    graph = Trace.load(out / "trace.npz")
    assert len(graph) == len(later) and first_divergence(later, graph) is None
    assert summary["state_digest"] == later.run_digest() and summary["lockstep_timeouts"] == 0
    for i in range(2):
        q, prov = load_policy(save / f"lab_robot{i + 1}.yaml")
        feasible = list(FEASIBLE_STATES)
        assert np.array_equal(q[feasible], w.Q[0, i][feasible]), i
        assert prov["trial"] == 2 and prov["learning"] is True
    assert "trial 3/3:" in log and (out / "curve.csv").exists() and (out / "curve.png").exists()
    rows = (out / "curve.csv").read_text().splitlines()
    assert len(rows) == 4 and rows[0].startswith("trial,episode,iterations,result")
    print(f"killed in trial 2, resumed from the trial-2 checkpoint: {results}, trials 2-3 and tables equal")


def test_world_0_of_the_engines_band_is_the_graphs_world():
    """graph_learning's band steps worlds 0..E-1 at once; world 0 must be twin_worlds' own."""
    from roleswitch_sim.experiments.graph.engine_twin import train_twin, twin_worlds
    from roleswitch_sim.experiments.graph.graph_learning import engine_band
    alone = train_twin(twin_worlds("lab", 2, 1, "qlearn", learning=True, max_iterations=15_000), 2, None)[1]
    band, cleared = engine_band(3, 2, seed=1, progress=lambda m: None)
    assert band[0] == alone and band[1] != alone, (band, alone)
    assert [[r < 15_000 for r in world] for world in band] == cleared       # cleared: every mine, under the cap
