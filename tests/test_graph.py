"""The node graph: world_sim + per-robot nodes as separate processes, in lockstep,
on this test's own ROS domain, discovery on loopback. Each test starts its own graph."""
from __future__ import annotations

import os
import signal
import subprocess
import time

import numpy as np
import pytest
import yaml

from conftest import ROOT, end_script, requires_ros, spin_until

pytestmark = [requires_ros]

ROBOT_NODES = ("blob_detector", "trigger_node", "role_selector", "behaviour")
ATTACK_ITERATIONS = 250    # lab, enemy out at 100: the seed-2 run intercepts by 170 and delivers a mine by 210
ATTACK_SEED = 2            # (on the camera graph seeds 1, 2, 4 intercept by 500, 5 and 6 do not)
LAB_YAML = ROOT / "ros_ws" / "src" / "roleswitch_sim" / "roleswitch_sim" / "maps" / "lab.yaml"


@pytest.fixture(scope="module", autouse=True)
def warm_kernels():
    """Compile / load every kernel the nodes call once, before any node starts."""
    from roleswitch_sim.tools.warmup import warm
    warm()


def lab_variant(tmp_path, **enemy) -> str:
    doc = yaml.safe_load(LAB_YAML.read_text())
    doc["enemy"].update(enemy)
    p = tmp_path / "lab_test.yaml"
    p.write_text(yaml.safe_dump(doc))
    return str(p)


def start_graph(processes, tmp_path, n=2, world=None, robot=None, selector=None, per_robot=None, composed=False):
    # a step taken without every answer changes the run: the seeded runs below must not need one
    # (a loaded machine can take > 0.2 s for a first answer); the kill test asks for a short one
    world = {"map": "lab", "robots": n, "mode": "lockstep", "lockstep_timeout": 5.0, "seed": 3,
             "image_noise": 2.0} | (world or {})
    procs = {"world_sim": processes.run("roleswitch_sim", "world_sim", params=world, log=tmp_path / "world_sim.log")}
    for i in range(1, n + 1):
        common = {"robot_index": i, "seed": 3, "mine_range": 6.0, "use_markers": 0.0,
                  "lockstep": world["mode"] == "lockstep"} | (robot or {})
        if composed:        # the four nodes in one process (robot_stack): every -p reaches each
            params = common | {"controller": "handcoded"} | (selector or {})
            procs[(i, "robot_stack")] = processes.run("roleswitch_robot", "robot_stack", namespace=f"/robot{i}",
                                                      params=params, log=tmp_path / f"robot{i}_robot_stack.log")
            continue
        for name in ROBOT_NODES:
            params = dict(common)
            if name == "role_selector":
                params |= {"controller": "handcoded"} | (selector or {})
            params |= (per_robot or {}).get((i, name), {})
            procs[(i, name)] = processes.run("roleswitch_robot", name, namespace=f"/robot{i}", params=params,
                                             log=tmp_path / f"robot{i}_{name}.log")
    return procs


class Observer:
    """A test-side node that records world_status, roles, events and poses."""

    def __init__(self, ctx, n=2) -> None:
        from nav_msgs.msg import Odometry
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node

        from roleswitch_msgs.msg import BehaviourEvent, Role, WorldStatus
        from roleswitch_robot.ros.convert import EVENTS_QOS, ROLE_QOS
        self.node = Node("observer", context=ctx)
        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(self.node)
        self.status = None
        self.roles = {i: [] for i in range(1, n + 1)}
        self.events = {i: [] for i in range(1, n + 1)}
        self.poses = {i: [] for i in range(1, n + 1)}
        self.node.create_subscription(WorldStatus, "/world_status", self._status, 10)
        for i in range(1, n + 1):
            self.node.create_subscription(Role, f"/robot{i}/role", lambda m, i=i: self.roles[i].append(m.role_name),
                                          ROLE_QOS)
            self.node.create_subscription(BehaviourEvent, f"/robot{i}/events",
                                          lambda m, i=i: self.events[i].append(m.event_name), EVENTS_QOS)
            self.node.create_subscription(Odometry, f"/robot{i}/pose", lambda m, i=i: self.poses[i].append(
                (time.monotonic(), m.twist.twist.linear.x, m.pose.pose.position.x, m.pose.pose.position.y)), 50)

    def _status(self, m) -> None:
        self.status = m

    def until(self, pred, timeout: float) -> bool:
        return spin_until(self.node, pred, timeout, executor=self.ex)

    def get(self, field: str, default=0):
        return getattr(self.status, field) if self.status is not None else default


def _dump_logs(tmp_path) -> str:
    return "\n".join(f"--- {p.name}\n" + p.read_text()[-1500:] for p in sorted(tmp_path.glob("*.log")))


def test_two_robots_deliver_a_mine_end_to_end_and_namespaces_never_cross(processes, rclpy_context, tmp_path):
    obs = Observer(rclpy_context)
    start_graph(processes, tmp_path)
    ok = obs.until(lambda: obs.get("mines_delivered") >= 1, 240)
    assert ok, f"no mine delivered by iteration {obs.get('iteration')}\n" + _dump_logs(tmp_path)
    # (d) every /robotN topic is published and subscribed only by /robotN nodes, world_sim and us
    node = obs.node
    names = node.get_node_names_and_namespaces()
    for i in (1, 2):
        assert {n for n, ns in names if ns == f"/robot{i}"} >= set(ROBOT_NODES), names
    for topic, _ in node.get_topic_names_and_types():
        for i in (1, 2):
            if not topic.startswith(f"/robot{i}/"):
                continue
            infos = node.get_publishers_info_by_topic(topic) + node.get_subscriptions_info_by_topic(topic)
            for info in infos:
                assert info.node_namespace == f"/robot{i}" or info.node_name in ("world_sim", "observer"), \
                    (topic, info.node_name, info.node_namespace)
    # blobs carry their own robot's camera frame
    from roleswitch_msgs.msg import Blobs
    frames = {1: set(), 2: set()}
    for i in (1, 2):
        node.create_subscription(Blobs, f"/robot{i}/blobs", lambda m, i=i: frames[i].add(m.header.frame_id), 10)
    obs.until(lambda: frames[1] and frames[2], 20)
    assert frames == {1: {"robot1/camera"}, 2: {"robot2/camera"}}
    # every node reports its health on /diagnostics
    from diagnostic_msgs.msg import DiagnosticArray
    diag: dict[str, dict] = {}
    node.create_subscription(DiagnosticArray, "/diagnostics", lambda m: diag.update(
        {st.name: {kv.key: kv.value for kv in st.values} | {"_level": st.level} for st in m.status}), 20)
    want = {"/world_sim", "/robot1/behaviour", "/robot2/role_selector"}
    assert obs.until(lambda: want <= set(diag), 10), diag.keys()
    assert int(diag["/world_sim"]["iteration"]) > 0 and diag["/world_sim"]["lockstep_timeouts"] == "0"
    assert float(diag["/robot1/behaviour"]["cmd_vel_hz"]) > 0 and int(diag["/robot1/behaviour"]["decisions"]) > 0
    assert int(diag["/robot2/role_selector"]["decisions"]) >= 0 and "role" in diag["/robot2/role_selector"]


def _run_to_the_end(processes, tmp_path, name: str, world: dict, timeout: float = 180, composed=False,
                    robot: dict | None = None) -> dict:
    """One whole lockstep run (world_sim exits at max_iterations); its summary.json."""
    import json
    out = tmp_path / name
    out.mkdir()
    procs = start_graph(processes, out, world={"exit_on_finish": True, "out_dir": str(out)} | world,
                        composed=composed, robot=robot)
    try:
        procs["world_sim"].wait(timeout)
    except Exception:  # noqa: BLE001 - report with the logs below
        pass
    for p in procs.values():
        processes.stop(p)
    assert (out / "summary.json").exists(), f"{name} did not finish in {timeout} s\n" + _dump_logs(out)
    return json.loads((out / "summary.json").read_text())


def test_a_scripted_enemy_attack_is_intercepted_by_a_soldier_and_a_run_is_reproducible(processes, tmp_path):
    """(b) and lockstep reproducibility: the same seed twice — once with a process per node,
    once with a process per robot (robot_stack) — gives the same world, bit for bit."""
    world = {"map": lab_variant(tmp_path, first_wait=100, wait=300), "max_iterations": ATTACK_ITERATIONS,
             "seed": ATTACK_SEED}
    first = _run_to_the_end(processes, tmp_path, "run1", world, robot={"seed": ATTACK_SEED})
    assert first["intercepts"] >= 1 and first["mines_delivered"] >= 1, first
    assert first["lockstep_timeouts"] == 0, first
    log = (tmp_path / "run1" / "world_sim.log").read_text()
    who = [r for r, counts in first["events"].items() if counts.get("ENEMY_INTERCEPTED")]
    assert who, first
    assert first["role_shares"][who[0]]["FORAGER"] > 0 and first["role_shares"][who[0]]["SOLDIER"] > 0, first
    second = _run_to_the_end(processes, tmp_path, "run2", world, composed=True, robot={"seed": ATTACK_SEED})
    same = ("iterations", "mines_delivered", "intercepts", "deaths", "repairs", "role_shares", "state_digest")
    assert {k: second[k] for k in same} == {k: first[k] for k in same}, (first, second, log[-2000:])
    print(f"intercept run: {first['intercepts']} intercepts in {first['iterations']} iterations, "
          f"{first['iterations_per_s']} it/s, digest {first['state_digest']} in both")


def test_a_dead_robot_is_repaired_by_a_mechanic(processes, rclpy_context, tmp_path):
    # robot2 (just ahead of robot1 at the start) gets stuck early; the enemy stays away
    obs = Observer(rclpy_context)     # first: the run's early events must not go by unseen
    start_graph(processes, tmp_path, world={"stuck_at": "['robot2:20']",
                                            "map": lab_variant(tmp_path, first_wait=100000)})
    ok = obs.until(lambda: obs.get("repairs") >= 1, 240)
    assert ok, f"no repair by iteration {obs.get('iteration')}\n" + _dump_logs(tmp_path)
    obs.until(lambda: "REPAIRED" in obs.events[2], 10)
    assert "REPAIRED" in obs.events[2] and "ROBOT_FIXED" in obs.events[1]
    assert "MECHANIC" in obs.roles[1]
    assert obs.get("robot_states")[1] == 0       # robot2 alive again


def test_real_time_mode_runs_on_drivers_topics(processes, rclpy_context, tmp_path):
    """Real time (composed robots): the world follows cmd_vel and learns each robot's role
    from its answers; cmd_vel keeps flowing at cmd_rate; the
    electromagnet is latched for a driver that starts late; a driver offering incompatible
    QoS on a hardware topic is still reported."""
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Bool

    from roleswitch_msgs.msg import Role, WorldStatus
    from roleswitch_robot.ros.convert import MAGNET_QOS
    obs = Observer(rclpy_context)
    seen_world_roles = {1: set(), 2: set()}
    published_roles = {1: set(), 2: set()}
    cmd_times = []

    def on_status(m):
        obs.status = m
        for i in (1, 2):
            seen_world_roles[i].add(m.robot_roles[i - 1])
    obs.node.create_subscription(WorldStatus, "/world_status", on_status, 10)
    for i in (1, 2):
        obs.node.create_subscription(Role, f"/robot{i}/role", lambda m, i=i: published_roles[i].add(m.role), 50)
    obs.node.create_subscription(Twist, "/robot1/cmd_vel", lambda m: cmd_times.append(time.monotonic()), 50)
    start_graph(processes, tmp_path, world={"mode": "realtime", "rate_hz": 10.0,
                                            "map": lab_variant(tmp_path, first_wait=30, wait=100000)},
                composed=True)
    # a robot that saw the enemy becomes a SOLDIER (when depends on the cameras: real time
    # does not repeat), and the world knows it
    assert obs.until(lambda: any(Role.SOLDIER in published_roles[i] for i in (1, 2)), 120), \
        (published_roles, _dump_logs(tmp_path))
    assert obs.until(lambda: all(published_roles[i] <= seen_world_roles[i] | {Role.NONE} for i in (1, 2)), 5), \
        (published_roles, seen_world_roles)
    # cmd_vel keeps flowing at about cmd_rate (10 Hz) or more: decisions, the watchdog in the gaps
    t_end = cmd_times[-1]
    rate = sum(1 for t in cmd_times if t > t_end - 3.0) / 3.0
    assert rate >= 7.0, rate
    # a late-joining electromagnet driver gets the current state at once
    got = []
    obs.node.create_subscription(Bool, "/robot1/electromagnet", lambda m: got.append(m.data), MAGNET_QOS)
    assert obs.until(lambda: got, 5), "electromagnet state not latched"
    # a driver publishing best-effort odometry does not match behaviour's reliable pose: warned
    bad = obs.node.create_publisher(Odometry, "/robot2/pose",
                                    QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
    log = tmp_path / "robot2_robot_stack.log"
    assert obs.until(lambda: "incompatible QoS" in log.read_text(), 10), log.read_text()[-2000:]
    obs.node.destroy_publisher(bad)


@pytest.mark.parametrize("floor", ["-1", "abc", "4px"])
def test_sim_sh_refuses_a_detector_floor_that_is_no_number_in_one_line(floor):
    r = subprocess.run(["bash", str(ROOT / "scripts" / "sim.sh"), "--detector-floor", floor],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and r.stderr.strip() == \
        f"sim.sh: --detector-floor must be a number >= 0 [px], got '{floor}'", r.stderr


def test_killing_one_behaviour_stops_that_robot_and_a_restart_resumes(processes, rclpy_context, tmp_path):
    obs = Observer(rclpy_context)
    procs = start_graph(processes, tmp_path, world={"lockstep_timeout": 0.2})   # steps on without robot1
    assert obs.until(lambda: obs.get("iteration") >= 100 and obs.poses[1] and abs(obs.poses[1][-1][1]) > 0.05, 120), \
        _dump_logs(tmp_path)
    victim = procs[(1, "behaviour")]
    os.killpg(victim.pid, signal.SIGKILL)
    t_kill = time.monotonic()
    victim.wait(5)
    assert obs.until(lambda: obs.poses[1] and obs.poses[1][-1][0] > t_kill and obs.poses[1][-1][1] == 0.0, 3)
    stopped_at = next(t for t, v, _, _ in obs.poses[1] if t > t_kill and v == 0.0)
    # the first step after its answer timed out (0.2 s) stops it; the rest is one step and the
    # pose's way to us, which beside a full load on both cores took 0.33 s (0.53 s in all)
    assert stopped_at - t_kill < 1.0, stopped_at - t_kill
    # the other robot keeps working
    p2 = obs.poses[2][-1]
    assert obs.until(lambda: np.hypot(obs.poses[2][-1][2] - p2[2], obs.poses[2][-1][3] - p2[3]) > 0.05, 30)
    # robot1 stays still while its behaviour is gone ...
    x1 = obs.poses[1][-1][2:]
    obs.until(lambda: False, 1.5)
    assert np.allclose(obs.poses[1][-1][2:], x1)
    # ... and moves again after a restart
    processes.run("roleswitch_robot", "behaviour", namespace="/robot1", params={"robot_index": 1, "seed": 3,
                                                                                 "mine_range": 6.0, "use_markers": 0.0,
                                                                                 "lockstep": True},
                  log=tmp_path / "robot1_behaviour_restarted.log")
    assert obs.until(lambda: np.hypot(obs.poses[1][-1][2] - x1[0], obs.poses[1][-1][3] - x1[1]) > 0.05, 60), \
        _dump_logs(tmp_path)


def test_policy_transfer_role_selector_decides_as_the_engine(processes, rclpy_context, tmp_path):
    """A policy trained by the fast engine, loaded into role_selector (learning off), gives
    the engine's role decision for the engine's trigger sequence."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from roleswitch_msgs.msg import Role, Triggers
    from roleswitch_robot.core.layout import R_EV_DELIVERED, R_EV_FIXED, R_EV_REPAIRED, R_ROLE, R_STATUS
    from roleswitch_robot.core.params import RobotParams
    from roleswitch_robot.core.policy import save_policy
    from roleswitch_robot.core.robot import select_role_bits
    from roleswitch_robot.core.teams import qlearn_team
    from roleswitch_robot.core.triggers import trigger_bits_of
    from roleswitch_robot.ros.convert import stamp_of
    from roleswitch_sim.experiments.protocol.task import Task, run_task
    from roleswitch_sim.world.maps import load_map
    from roleswitch_sim.world.state import Worlds

    # train in the engine, save robot 1's table as a policy file
    _, trained = run_task(Task(experiment="policy", map="lab", team="qlearn", team_size=2, seed=5, trials=1, training_trials=3,
                              reward_fn="R4", learning_rate=0.3, exploration_rate=0.3, exploration_decay=0.9,
                              max_iterations=100_000), return_worlds=True)
    q = trained.Q[0, 0].copy()
    policy = tmp_path / "lab_robot1.yaml"
    save_policy(policy, q, {"map": "lab"})
    # an engine run with that table frozen: record robot 1's trigger bits and roles
    frozen = RobotParams(learning=0.0)
    import dataclasses
    spec = dataclasses.replace(load_map("lab"), enemy_first_wait=30, enemy_wait=150)   # triggers that change
    w = Worlds(spec, qlearn_team(2), 1, seed=9, params=frozen)
    w.Q[0, 0] = q
    bits, engine_roles = [], []
    while len(bits) < 1500 and not w.done[0]:
        had_event = w.R[0, 0, R_EV_DELIVERED] + w.R[0, 0, R_EV_FIXED] + w.R[0, 0, R_EV_REPAIRED] > 0
        if had_event or w.R[0, 0, R_STATUS] != 0:
            break                               # the trigger-only replay below has no events or deaths
        w.step(1)
        bits.append(int(trigger_bits_of(w.P[0, 0], w.params[0, 0])))
        engine_roles.append(int(w.R[0, 0, R_ROLE]))
    assert len(bits) > 50 and len(set(bits)) >= 2 and len(set(engine_roles)) >= 2, (bits, engine_roles)
    # the same sequence through the core function the node runs
    from roleswitch_robot.core import qlearner as ql
    from roleswitch_robot.core import rng
    from roleswitch_robot.core.layout import new_robot_row
    from roleswitch_robot.core.teams import QLEARN
    r = new_robot_row(0, 0, 0, 0, QLEARN)
    ql.start_trial(r, 0, frozen.array())
    st = rng.stream_states(3, [1])
    replay = []
    for b in bits:
        role = int(select_role_bits(r, q, frozen.array(), st, 0, b))
        r[R_ROLE] = role
        replay.append(role)
    assert replay == engine_roles
    # and through the node
    processes.run("roleswitch_robot", "role_selector", namespace="/robot1",
                  params={"policy": str(policy), "learning": False, "robot_index": 1},
                  log=tmp_path / "role_selector.log")
    node = Node("transfer_test", context=rclpy_context)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    got = {}
    from roleswitch_robot.ros.convert import ROLE_QOS
    sub = node.create_subscription(Role, "/robot1/role", lambda m: got.__setitem__(m.iteration, m.role), ROLE_QOS)
    pub = node.create_publisher(Triggers, "/robot1/triggers", 100)
    assert spin_until(node, lambda: pub.get_subscription_count() > 0 and sub.get_publisher_count() > 0,
                      30, executor=ex), _dump_logs(tmp_path)
    for k, b in enumerate(bits):
        t = Triggers()
        t.header.stamp = stamp_of(k * 0.1)
        t.detect_enemy, t.is_invasion, t.detect_dead, t.is_dieoff = bool(b & 8), bool(b & 4), bool(b & 2), bool(b & 1)
        # matching is not atomic (either reader may match a moment late): re-send until answered;
        # the node answers a re-sent iteration with the same role, as it does for the world
        for _ in range(20):
            pub.publish(t)
            if spin_until(node, lambda k=k: k in got, 1.0, executor=ex):
                break
    assert [got.get(k) for k in range(len(bits))] == engine_roles
    print(f"transfer: {len(bits)} iterations, {len(set(bits))} trigger states, roles {sorted(set(engine_roles))}")


def test_sim_sh_records_mcap_and_ctrl_c_stops_exactly_its_processes(tmp_path):
    import re
    import subprocess

    from mcap_ros2.reader import read_ros2_messages
    out = tmp_path / "sim"
    proc = subprocess.Popen(["bash", str(ROOT / "scripts" / "sim.sh"), "--map", "lab", "--robots", "2", "--out",
                             str(out), "--record", str(out / "rec.mcap")],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    pids: list[int] = []
    try:
        line = proc.stdout.readline()
        pids = [int(p) for p in re.search(r"PIDs ([\d ]+)\)", line).group(1).split()]
        assert len(pids) == 1 + 1 + 2 * 4, line            # world_sim, recorder, 4 nodes per robot
        log = out / "logs" / "world_sim.log"
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and "every robot answered" not in (log.read_text() if log.exists() else ""):
            time.sleep(0.5)
        time.sleep(5.0)                                     # let it run and record a while
        proc.send_signal(signal.SIGINT)                     # Ctrl-C to the script only
        rest = proc.communicate(timeout=30)[0]
    finally:
        if proc.poll() is None:
            end_script(proc, pids)
    assert proc.returncode is not None and "stopped" in rest
    for pid in pids:
        assert not os.path.exists(f"/proc/{pid}") or open(f"/proc/{pid}/stat").read().split()[2] == "Z", pid
    topics = {}
    for m in read_ros2_messages(str(out / "rec.mcap")):
        topics[m.channel.topic] = topics.get(m.channel.topic, 0) + 1
    for t in ("/world_status", "/robot1/cmd_vel", "/robot2/pose", "/robot1/blobs", "/robot2/role",
              "/robot1/camera/image_raw", "/robot2/sonar/cloud"):
        assert topics.get(t, 0) > 0, (t, topics)
    from roleswitch_sim.tools.views import referenced_topics
    assert referenced_topics(2) <= set(topics), referenced_topics(2) - set(topics)   # the shipped views see data
    # Foxglove / RViz can place everything: /tf and /tf_static resolve every header's frame
    parent, frames = {}, set()
    for m in read_ros2_messages(str(out / "rec.mcap")):
        if m.channel.topic in ("/tf", "/tf_static"):
            for t in m.ros_msg.transforms:
                parent[t.child_frame_id] = t.header.frame_id
        elif hasattr(m.ros_msg, "header") and m.ros_msg.header.frame_id:
            frames.add(m.ros_msg.header.frame_id)
    assert {"robot1/odom", "robot1/camera", "robot2/sonar"} <= frames, frames     # each resolves via base_link
    for f in frames:
        seen = f
        while seen in parent and seen != "world":
            seen = parent[seen]
        assert seen == "world", (f, parent)


def test_sim_sh_reports_a_dead_node_and_fails_when_world_sim_is_killed(tmp_path):
    import re
    import subprocess
    out = tmp_path / "sim"
    proc = subprocess.Popen(["bash", str(ROOT / "scripts" / "sim.sh"), "--map", "lab", "--robots", "1", "--composed",
                             "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    pids: list[int] = []
    try:
        line = proc.stdout.readline()
        pids = [int(p) for p in re.search(r"PIDs ([\d ]+)\)", line).group(1).split()]
        world, robot = pids
        log = out / "logs" / "world_sim.log"
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and "every robot answered" not in (log.read_text() if log.exists() else ""):
            time.sleep(0.5)
        os.kill(robot, signal.SIGKILL)                      # a node crashes: said at once
        said = ""
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and "robot1" not in said:
            said += proc.stdout.readline()
        assert f"robot1 (PID {robot}) ended by itself with exit code 137" in said, said
        os.kill(world, signal.SIGKILL)                      # the world dies: sim.sh fails
        rest = proc.communicate(timeout=30)[0]
        assert proc.returncode == 1 and f"world_sim (PID {world}) exited with code 137" in rest, rest
    finally:
        end_script(proc, pids)


def test_read_only_parameters_refuse_set_and_live_ones_change(processes, rclpy_context, tmp_path):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import GetParameters, SetParameters
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    processes.run("roleswitch_robot", "role_selector", namespace="/robot7", log=tmp_path / "role_selector.log")
    node = Node("param_tester", context=rclpy_context)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    set_cli = node.create_client(SetParameters, "/robot7/role_selector/set_parameters")
    get_cli = node.create_client(GetParameters, "/robot7/role_selector/get_parameters")
    assert spin_until(node, lambda: set_cli.service_is_ready() and get_cli.service_is_ready(), 60, ex), \
        (tmp_path / "role_selector.log").read_text()

    def call(cli, req):
        fut = cli.call_async(req)
        assert spin_until(node, fut.done, 10, ex)
        return fut.result()

    def param(name, **value):
        kind = {"bool_value": ParameterType.PARAMETER_BOOL, "double_value": ParameterType.PARAMETER_DOUBLE,
                "integer_value": ParameterType.PARAMETER_INTEGER}[next(iter(value))]
        return Parameter(name=name, value=ParameterValue(type=kind, **value))

    res = call(set_cli, SetParameters.Request(parameters=[param("seed", integer_value=5),
                                                          param("exploration_rate", double_value=0.05),
                                                          param("learning", bool_value=False),
                                                          param("exploration_rate", double_value=3.0)]))
    ok = [r.successful for r in res.results]
    assert ok == [False, True, True, False], [(r.successful, r.reason) for r in res.results]
    assert "read-only" in res.results[0].reason.lower() and "[0, 1]" in res.results[3].reason
    got = call(get_cli, GetParameters.Request(names=["exploration_rate", "learning", "seed"])).values
    assert (got[0].double_value, got[1].bool_value) == (0.05, False) and got[2].integer_value != 5
    log = (tmp_path / "role_selector.log").read_text()
    assert "parameter exploration_rate set to 0.05" in log and "parameter learning set to False" in log
    ex.shutdown()
    node.destroy_node()
