"""world_sim's parts without a running graph: the stepping clock, the run
metrics, the message builders and the named world API they read."""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import requires_ros
from roleswitch_robot.core.layout import R_STATUS
from roleswitch_robot.core.status import ALIVE, STUCK
from roleswitch_robot.core.teams import homogeneous_team
from roleswitch_sim.nodes.run_metrics import RunMetrics
from roleswitch_sim.nodes.stepping import StepClock
from roleswitch_sim.world.maps import load_map
from roleswitch_sim.world.state import Worlds


# ---------------------------------------------------------------- the stepping clock
def test_lockstep_waits_for_every_first_answer_then_steps_when_all_answered():
    c = StepClock("lockstep", lockstep_timeout=0.5, resend=0.1, startup_timeout=60.0, now=0.0)
    c.sent(0.0, first=True)
    d = c.tick(0.05, k=0, answered=[0, -1])
    assert d.action == "wait" and not d.started
    d = c.tick(0.2, k=0, answered=[0, -1])
    assert d.action == "resend" and d.resend_to == [1]
    assert not c.all_answered([0, 0], 0)          # still starting up: the tick decides
    d = c.tick(0.3, k=0, answered=[0, 0])
    assert d.action == "step" and d.fresh == [True, True] and d.started and not d.silent
    assert c.all_answered([1, 1], 1) and not c.all_answered([1, 0], 1)


def test_lockstep_steps_without_a_silent_robot_after_the_timeout_and_counts_it():
    c = StepClock("lockstep", lockstep_timeout=0.5, resend=0.1, now=0.0)
    c.tick(0.0, 0, [0, 0, 0])                     # started
    c.sent(1.0, first=True)
    assert c.tick(1.05, 1, [1, 0, 1]).action == "wait"
    d = c.tick(1.2, 1, [1, 0, 1])
    assert d.action == "resend" and d.resend_to == [1]
    c.sent(1.2, first=False)
    d = c.tick(1.51, 1, [1, 0, 1])
    assert d.action == "step" and d.fresh == [True, False, True] and d.silent == [1] and c.timeouts == 1


def test_startup_gives_up_on_a_robot_that_never_answers():
    c = StepClock("lockstep", startup_timeout=5.0, now=0.0)
    d = c.tick(11.0, 0, [0, -1])
    assert d.gave_up == [1] and not c.waiting
    assert c.tick(11.1, 0, [0, -1]).action in ("wait", "resend", "step")


def test_startup_names_who_keeps_the_run_waiting_every_10_s():
    c = StepClock("lockstep", startup_timeout=60.0, now=0.0)
    assert c.tick(5.0, 0, [-1, 0]).waiting_for == []
    assert c.tick(10.5, 0, [-1, 0]).waiting_for == [0]
    assert c.tick(12.0, 0, [-1, 0]).waiting_for == []


def test_realtime_steps_every_tick_and_stops_robots_with_stale_commands():
    c = StepClock("realtime", cmd_timeout=0.6, now=0.0)
    d = c.tick(0.1, 0, [0, 0], cmd_age=[0.1, 0.7])
    assert d.action == "step" and d.fresh == [True, False]
    assert not c.all_answered([5, 5], 5)          # real time never steps on an answer


def test_realtime_settles_on_iteration_0_before_its_first_step():
    """After every robot's first answer, real time re-sends iteration 0 to every robot for
    `settle` s (start-up's costs), then steps every tick; the time limit counts from then."""
    c = StepClock("realtime", settle=2.0, time_limit=3.0, now=0.0)
    assert c.tick(0.5, 0, [-1, 0]).action in ("resend", "wait")          # still starting up
    d = c.tick(1.0, 0, [0, 0])
    assert d.action == "resend" and d.resend_to == [0, 1] and not d.started
    c.sent(1.0, False)
    assert c.tick(1.05, 0, [0, 0]).action == "wait"                        # re-sent 50 ms ago
    assert c.tick(2.9, 0, [0, 0]).action == "resend"
    d = c.tick(3.0, 0, [0, 0], cmd_age=[0.0, 0.0])
    assert d.action == "step" and d.started
    assert c.tick(5.9, 1, [1, 1], cmd_age=[0.0, 0.0]).action == "step"      # 2.9 s of 3 running
    assert c.tick(6.1, 1, [1, 1], cmd_age=[0.0, 0.0]).action == "time_limit"
    lock = StepClock("lockstep", settle=2.0, now=0.0)                        # lockstep never settles
    lock.tick(0.1, 0, [0])
    assert lock.tick(0.2, 0, [0]).action == "step"


def test_time_limit_ends_a_running_world_only():
    c = StepClock("lockstep", time_limit=2.0, startup_timeout=60.0, now=0.0)
    assert c.tick(3.0, 0, [-1]).action != "time_limit"       # start-up does not count
    c.tick(3.1, 0, [0])
    assert c.tick(5.2, 1, [0]).action == "time_limit"


def test_a_bad_mode_is_refused_by_name():
    with pytest.raises(ValueError, match="'telepathy'"):
        StepClock("telepathy")


# ---------------------------------------------------------------- metrics and the named API
def _lab(n=2, seed=3) -> Worlds:
    return Worlds(load_map("lab"), homogeneous_team(n), 1, seed=seed)


def test_run_metrics_count_roles_of_live_robots_and_digest_the_state():
    w1, w2 = _lab(), _lab()
    m1, m2 = RunMetrics(2), RunMetrics(2)
    for w, m in ((w1, m1), (w2, m2)):
        for _ in range(5):
            m.stepping(w, 0, roles=[0, 1])
            w.apply_rules(0)
            m.stepped(w, 0, missed=0)
    assert m1.digest.hexdigest() == m2.digest.hexdigest()
    assert m1.role_time.tolist() == [[5, 0, 0], [0, 5, 0]]
    w1.R[0, 1, R_STATUS] = STUCK      # a dead robot runs no role
    m1.stepping(w1, 0, roles=[0, 1])
    m1.stepped(w1, 0, missed=1)
    assert m1.role_time[1, 1] == 5 and m1.missed == 1 and m1.digest.hexdigest() != m2.digest.hexdigest()
    m1.answer(k=3, current=3, latency=0.01, realtime=False)
    m1.answer(k=2, current=3, latency=0.02, realtime=True)
    s = m1.summary(w1, 0, ["robot1", "robot2"], "realtime", 3, 1.0, 0, {})
    assert s["late_answers"] == 1 and s["latency_ms_p50"] == 10.0 and s["lockstep_timeouts"] is None
    assert s["role_shares"]["robot1"]["FORAGER"] == 1.0 and s["iterations"] == 5


def test_named_read_outs_match_the_state():
    w = _lab()
    assert w.done.tolist() == [False] and w.iteration.tolist() == [0]
    assert (w.robot_status(0) == ALIVE).all() and w.alive(0).all()
    poses = w.robot_poses(0)
    assert poses.shape == (2, 3) and np.isfinite(poses).all()
    pole, x, y = w.dead_pole(0)
    assert not pole
    w.set_dead_pole(0, True, 1.0, 2.0)
    assert w.dead_pole(0) == (True, 1.0, 2.0)
    w.set_command(0, 1, 0.3, -0.2, True, role=2)
    assert w.robot_commands(0)[1].tolist() == [0.3, -0.2] and w.robot_roles(0)[1] == 2
    w.end_run(0)
    assert w.done[0] and w.result[0] == 0
    assert w.mines_left(0) == w.n_mines and w.counters(0)["mines_delivered"] == 0


def test_the_teleop_enemy_keeps_its_heading_in_its_own_slot():
    from roleswitch_sim.world.world_layout import W_EN_HEADING, W_EN_TX, W_EN_TY, W_EN_X, W_EN_Y
    w = Worlds(load_map("lab"), homogeneous_team(2), 1, seed=1, teleop_enemy=True)
    w.W[0, W_EN_X], w.W[0, W_EN_Y] = 2.0, 1.5
    retreat = (w.W[0, W_EN_TX], w.W[0, W_EN_TY])
    w.move_teleop_enemy(0, 0.5, 1.0, 0.1)          # heading 0: along +x
    w.move_teleop_enemy(0, 0.5, 0.0, 0.1)          # heading 0.1 rad
    x, y = w.enemy_pose(0)
    assert x == pytest.approx(2.0 + 0.05 + 0.05 * math.cos(0.1)) and y == pytest.approx(1.5 + 0.05 * math.sin(0.1))
    assert w.W[0, W_EN_HEADING] == pytest.approx(0.1) and (w.W[0, W_EN_TX], w.W[0, W_EN_TY]) == retreat


def test_the_teleop_enemy_obeys_the_human_shown_hidden_and_taken_out_by_an_intercept():
    """The human's enemy is in the arena from the start (the map's scripted
    wait does not apply), moves whether shown or hidden, stays hidden until shown (no timer),
    and a soldier's intercept takes it out where it stands; a scripted enemy refuses."""
    from roleswitch_robot.core.layout import R_ROLE, R_X, R_Y
    from roleswitch_robot.core.roles import SOLDIER
    spec = load_map("lab")
    assert spec.enemy_first_wait >= 100
    w = Worlds(spec, homogeneous_team(2), 1, seed=1, teleop_enemy=True)
    w.reset()
    assert w.enemy_active(0)
    w.set_enemy_shown(0, False)
    x0, y0 = w.enemy_pose(0)
    w.move_teleop_enemy(0, 0.5, 0.0, 0.1)
    assert w.enemy_pose(0) != (x0, y0)             # carried while hidden
    for _ in range(spec.enemy_first_wait + spec.enemy_wait + 10):
        w.apply_rules(0)
    assert not w.enemy_active(0)                    # no script brings it back
    w.set_enemy_shown(0, True)
    assert w.enemy_active(0)
    ex, ey = w.enemy_pose(0)
    w.R[0, 0, R_ROLE] = SOLDIER
    w.R[0, 0, R_X], w.R[0, 0, R_Y] = ex + 0.5, ey    # within the 1 m intercept radius
    w.R[0, 1, R_X], w.R[0, 1, R_Y] = ex + 3.0, ey
    w.apply_rules(0)
    assert not w.enemy_active(0) and w.enemy_pose(0) == (ex, ey) and w.counters(0)["intercepts"] == 1
    scripted = Worlds(spec, homogeneous_team(2), 1, seed=1)
    with pytest.raises(ValueError, match="scripted"):
        scripted.set_enemy_shown(0, True)


# ---------------------------------------------------------------- message builders
@requires_ros
def test_message_builders_carry_the_world():
    from visualization_msgs.msg import Marker

    from roleswitch_msgs.msg import BehaviourEvent, Role
    from roleswitch_robot.core.events import EV_FIXED, EV_PICKED
    from roleswitch_robot.ros.convert import stamp_of
    from roleswitch_sim.nodes import world_messages as msgs
    w = _lab()
    stamp = stamp_of(1.0)
    w.E[0, 1, EV_PICKED] = 1
    w.E[0, 1, EV_FIXED] = 2
    ev = msgs.events(w, 0, 1, stamp, 10)
    assert [(m.event, m.event_name, m.iteration) for m in ev] == \
        [(BehaviourEvent.MINE_PICKED, "MINE_PICKED", 10)] + [(BehaviourEvent.ROBOT_FIXED, "ROBOT_FIXED", 10)] * 2
    st = msgs.robot_status(w, 0, 1, stamp, 10)
    assert st.alive and st.colour == "blue" and st.event_count == 3 and st.iteration == 10
    w.R[0, 0, R_STATUS] = STUCK
    st = msgs.robot_status(w, 0, 0, stamp, 10)
    assert not st.alive and st.colour == "yellow" and st.state == 2
    od = msgs.odometry(w, 0, 1, stamp, "robot2")
    x, y, th = w.robot_poses(0)[1]
    assert (od.header.frame_id, od.child_frame_id) == ("robot2/odom", "robot2/base_link")
    assert (od.pose.pose.position.x, od.pose.pose.position.y) == (x, y)
    assert 2 * math.atan2(od.pose.pose.orientation.z, od.pose.pose.orientation.w) == pytest.approx(th)
    ws = msgs.world_status(w, 0, stamp, ["robot1", "robot2"], [Role.SOLDIER, Role.FORAGER])
    assert list(ws.robot_roles) == [Role.NONE, Role.FORAGER] and ws.mines_left == w.n_mines
    arr = msgs.world_markers(w, 0)
    assert arr.markers[0].action == Marker.DELETEALL
    assert sum(m.ns == "mines" for m in arr.markers) == w.n_mines
    assert not ws.dead_pole and not any(m.ns == "dead_pole" for m in arr.markers)
    w.set_dead_pole(0, True, 2.0, 3.0)
    trails = np.zeros((w.N, 700, 2))
    trails[1, :, 0] = np.arange(700)
    ws = msgs.world_status(w, 0, stamp, ["robot1", "robot2"], [Role.SOLDIER, Role.FORAGER])
    assert ws.dead_pole and (ws.dead_pole_position.x, ws.dead_pole_position.y) == (2.0, 3.0)
    arr = msgs.world_markers(w, 0, trails=trails)
    pole = [m for m in arr.markers if m.ns == "dead_pole"]
    assert len(pole) == 1 and (pole[0].pose.position.x, pole[0].pose.position.y) == (2.0, 3.0)
    strips = [m for m in arr.markers if m.ns == "trails"]
    assert [m.id for m in strips] == [0, 1] and all(m.type == Marker.LINE_STRIP for m in strips)
    assert len(strips[1].points) == msgs.TRAIL_POINTS and strips[1].points[-1].x == 699.0   # the newest kept


@requires_ros
def test_the_blob_overlay_outlines_every_blob_in_the_images_header():
    from roleswitch_msgs.msg import Blob, Blobs
    from roleswitch_robot.ros.convert import OVERLAY_RGB, blobs_to_image_marker, stamp_of
    msg = Blobs()
    msg.header.stamp, msg.header.frame_id = stamp_of(2.5), "robot1/camera"
    msg.blobs = [Blob(kind=Blob.KIND_ENEMY, x=10, y=20, width=4, height=30),
                 Blob(kind=Blob.KIND_MINE, x=100, y=50, width=2, height=9)]
    m = blobs_to_image_marker(msg)
    assert m.header == msg.header and len(m.points) == 16 and len(m.outline_colors) == 16
    xs = sorted({p.x for p in m.points[:8]})
    ys = sorted({p.y for p in m.points[:8]})
    assert (xs, ys) == ([10.0, 14.0], [20.0, 50.0])
    assert (m.outline_colors[0].r, m.outline_colors[0].g, m.outline_colors[0].b) == OVERLAY_RGB[Blob.KIND_ENEMY]
    assert (m.outline_colors[8].r, m.outline_colors[8].g) == OVERLAY_RGB[Blob.KIND_MINE][:2]
    assert blobs_to_image_marker(Blobs()).points == []


WORLD_SIM_CASES = [   # parameter, value, what world_sim must say
    ("enemy", "telepathy", "parameter enemy must be one of scripted, teleop, got 'telepathy'"),
    ("camera_model", "fisheye", "parameter camera_model: unknown camera model 'fisheye'; expected one of: ideal,"),
    ("mode", "fast", "parameter mode must be one of lockstep, realtime, got 'fast'"),
    ("perception", "telepathic", "parameter perception must be one of camera, geometric, camera_sensor, got 'telepathic'"),
    ("stuck_at", "['robot9:10']", "parameter stuck_at: expected 'robotN:ITERATION' with N in 1..2"),
    ("resend", "-1.0", "parameter resend must be a positive number, got -1.0"),
    ("enemy_speed", "-0.5", "parameter world setting enemy_speed must be > 0 (0: the map's), got -0.5"),
]


def test_a_world_setting_reaches_the_engines_row_by_its_own_name():
    """maps.WORLD_SETTINGS: each world_sim setting (enemy_speed, intercept_radius,
    hazard_max_interval) is the MapSpec field of that name and the engine's world parameter
    slot WP_<NAME>, and a value given by name lands in that slot."""
    import dataclasses

    from roleswitch_robot.core.teams import homogeneous_team
    from roleswitch_sim.world import world_layout
    from roleswitch_sim.world.maps import WORLD_SETTINGS, MapError, MapSpec, load_map, with_settings
    from roleswitch_sim.world.state import Worlds
    lab = load_map("lab")
    assert with_settings(lab, {"enemy_speed": 0, "intercept_radius": 0.0}) == lab      # 0: the map's own
    values = {"enemy_speed": 0.75, "intercept_radius": 2.0, "hazard_max_interval": 500}
    assert {name for name, _, _ in WORLD_SETTINGS} == set(values)
    faster = with_settings(lab, values)
    w = Worlds(faster, homogeneous_team(2), 1, 1)
    fields = {f.name for f in dataclasses.fields(MapSpec)}
    for name, value in values.items():
        assert name in fields and getattr(faster, name) == value != getattr(lab, name)
        assert w.wp[getattr(world_layout, "WP_" + name.upper())] == value, name
    with pytest.raises(MapError, match="unknown world setting 'enemy_sped'"):
        with_settings(lab, {"enemy_sped": 1.0})


@pytest.fixture(scope="module")
def world_sim_answers(tmp_path_factory):
    """world_sim's main on each case, one after another in one process (conftest.run_mains)."""
    from conftest import run_mains
    folder = tmp_path_factory.mktemp("world_sim")
    runs = run_mains([("world_sim", ["--ros-args", "-p", f"{p}:={v}"], folder) for p, v, _ in WORLD_SIM_CASES])
    return {p: r for (p, _, _), r in zip(WORLD_SIM_CASES, runs)}


@requires_ros
@pytest.mark.parametrize("param, value, says", WORLD_SIM_CASES)
def test_world_sim_refuses_a_bad_parameter_in_one_line(param, value, says, world_sim_answers):
    rc, err, out = world_sim_answers[param]
    assert rc != 0
    assert says in err + out, err[-2000:]
    assert "Traceback" not in err


def _rotate(q, v):
    """v rotated by the (x, y, z, w) quaternion q, by an independent path (the matrix)."""
    x, y, z, w = q
    m = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    return m @ np.asarray(v, float)


@requires_ros
def test_transforms_link_every_frame_to_the_world_and_the_camera_looks_ahead():
    from roleswitch_robot.ros.convert import stamp_of
    from roleswitch_sim.nodes import world_messages as msgs
    w = _lab()
    names = ["robot1", "robot2"]
    tilt = 0.2
    static = msgs.static_transforms(names, 0.5, tilt, stamp_of(0.0))
    dynamic = msgs.robot_transforms(w, 0, names, stamp_of(0.1))
    parent = {t.child_frame_id: t for t in static.transforms + dynamic.transforms}
    for n in names:
        for frame in (msgs.odom_frame(n), msgs.base_frame(n), msgs.camera_frame(n), msgs.sonar_frame(n)):
            f, hops = frame, 0
            while f in parent and hops < 10:
                f, hops = parent[f].header.frame_id, hops + 1
            assert f == msgs.WORLD_FRAME, frame
    cam = parent["robot1/camera"].transform
    q = (cam.rotation.x, cam.rotation.y, cam.rotation.z, cam.rotation.w)
    ahead = _rotate(q, (0, 0, 1))          # the optical axis (z) in base_link: forward, pitched down by tilt
    assert ahead == pytest.approx([math.cos(tilt), 0.0, -math.sin(tilt)], abs=1e-12)
    assert _rotate(q, (1, 0, 0)) == pytest.approx([0, -1, 0], abs=1e-12)     # image x: to the robot's right
    assert cam.translation.z == 0.5
    sonar = parent["robot2/sonar"]
    assert sonar.header.frame_id == "robot2/base_link" and sonar.transform.translation.z == msgs.SONAR_HEIGHT
    x, y, th = w.robot_poses(0)[1]
    t = parent["robot2/base_link"].transform
    assert (t.translation.x, t.translation.y) == (x, y)
    assert _rotate((t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w), (1, 0, 0)) == \
        pytest.approx([math.cos(th), math.sin(th), 0.0], abs=1e-12)


@requires_ros
def test_role_selector_refuses_an_unknown_controller_in_one_line():
    import subprocess
    import sys

    from conftest import RS_RUN
    out = subprocess.run([sys.executable, str(RS_RUN), "roleswitch_robot", "role_selector", "--ros-args", "-p",
                          "controller:=telepathy"], capture_output=True, text=True, timeout=60)
    assert out.returncode != 0 and "Traceback" not in out.stderr, out.stderr[-2000:]
    assert "parameter controller: expected one of fixed, handcoded, qlearn, got 'telepathy'" in out.stderr


def test_compile_profile_attributes_compile_time_to_functions():
    import numba
    from numba.core import event

    from roleswitch_sim.tools.compile_profile import CompileTimes

    @numba.njit(cache=False)
    def _inner(x):
        return x + 1.0

    @numba.njit(cache=False)
    def _outer(x):
        return _inner(x) * 2.0

    listener = CompileTimes()
    event.register("numba:compile", listener)
    try:
        assert _outer(1.0) == 4.0
    finally:
        event.unregister("numba:compile", listener)
    names = {name.rsplit(".", 1)[-1]: (total, own) for name, total, own in listener.rows}
    assert {"_outer", "_inner"} <= set(names)
    assert names["_outer"][0] >= names["_inner"][0] and names["_outer"][1] <= names["_outer"][0]
    assert "_outer" in listener.table()


def test_a_realtime_world_that_falls_behind_names_the_robots_and_the_stage():
    from roleswitch_sim.nodes.run_metrics import RunMetrics
    m = RunMetrics(3)
    for k in range(50):                      # robot3 misses every other step; answers take 80 ms
        m.world_step(0.004)
        m.answer(k, k, 0.08, True, 2)
        m.missed_robots([2] if k % 2 else [])
    line = m.behind(["robot1", "robot2", "robot3"], 0.1)
    assert "robot3 25" in line and "robot1" not in line and "answers take 80-80 ms" in line, line
    assert m.behind(["robot1", "robot2", "robot3"], 0.1) is None        # a fresh window: nothing missed
    for _ in range(10):                      # world_sim itself is the slow stage
        m.world_step(0.09)
        m.missed_robots([0])
    assert "world_sim's own step takes 90 ms" in m.behind(["robot1", "robot2", "robot3"], 0.1)
