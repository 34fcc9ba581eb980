"""The hardware path: one robot's four nodes started by scripts/robot.sh, as on a Pioneer,
fed by a stand-in for its drivers — p2os-shaped `pose` and `sonar/cloud`, and camera images
through a degraded camera model (blur, Bayer mosaic, noise, JPEG, a barrel lens) with a
`camera_info` that carries its calibration (an off-centre principal point, D)."""
from __future__ import annotations

import math
import os
import re
import subprocess
import time

import numpy as np

from conftest import ROOT, end_script, requires_ros
from roleswitch_robot.core.roles import ROLES

ROBOT_SH = ROOT / "scripts" / "robot.sh"
POLICY = ROOT / "policies" / "lab_robot1.yaml"


class Driver:
    """A stand-in for p2os + a camera driver in /robot1, publishing at 10 Hz."""

    def __init__(self, node, model) -> None:
        from nav_msgs.msg import Odometry
        from rclpy.qos import qos_profile_sensor_data
        from sensor_msgs.msg import CameraInfo, Image, PointCloud2

        from roleswitch_robot.vision import Camera, load_palette
        from roleswitch_sim.vision.render import Renderer
        self.node, self.model = node, model
        self.camera = Camera(centre=(162.5, 118.0))      # another driver's calibration: off-centre, a real lens
        self.renderer = Renderer(load_palette(), self.camera)
        self.rng = np.random.default_rng(4)
        self.p_pose = node.create_publisher(Odometry, "/robot1/pose", 10)
        self.p_sonar = node.create_publisher(PointCloud2, "/robot1/sonar/cloud", qos_profile_sensor_data)
        self.p_image = node.create_publisher(Image, "/robot1/camera/image_raw", qos_profile_sensor_data)
        self.p_info = node.create_publisher(CameraInfo, "/robot1/camera/camera_info", qos_profile_sensor_data)
        self.poles: list = []
        self.camera_on = True
        # the lens as camera_model draws it, its remap maps made once (at 10 Hz a frame has
        # no time to make them); the rest of the model applied per frame
        import dataclasses

        import cv2
        lens = model.calibrated(self.camera)
        yy, xx = np.mgrid[0:self.camera.height, 0:self.camera.width].astype(np.float64) + 0.5
        u, v = lens.undistort(xx, yy)
        maps = ((u - 0.5).astype(np.float32), (v - 0.5).astype(np.float32))
        self._through_lens = lambda img: cv2.remap(img, *maps, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        self.flat_model = dataclasses.replace(model, distortion_k1=0.0)
        self.k = 0
        node.create_timer(0.1, self.tick)

    def tick(self) -> None:
        from nav_msgs.msg import Odometry

        from roleswitch_robot.ros.convert import bgr_to_image, sonar_to_cloud, stamp_of
        from roleswitch_sim.nodes.world_messages import camera_info
        from roleswitch_sim.vision.camera_model import degrade
        from roleswitch_sim.world.sensing import SONAR_ANGLES
        self.k += 1
        stamp = stamp_of(time.time())
        odom = Odometry()
        odom.header.stamp, odom.header.frame_id, odom.child_frame_id = stamp, "odom", "base_link"
        odom.pose.pose.orientation.w = 1.0
        self.p_pose.publish(odom)
        self.p_sonar.publish(sonar_to_cloud(np.full(16, 5.0), np.asarray(SONAR_ANGLES), 0.25, stamp, "base_link"))
        if self.camera_on:
            self.p_info.publish(camera_info(self.model.calibrated(self.camera).camera_info(), stamp, "camera"))
            img = degrade(self._through_lens(self.renderer.render(0.0, 0.0, 0.0, self.poles)), self.flat_model, self.rng)
            self.p_image.publish(bgr_to_image(img, stamp, "camera"))


@requires_ros
def test_robot_sh_on_stand_in_drivers_with_a_degraded_camera(rclpy_context, tmp_path):
    import rclpy
    from geometry_msgs.msg import Twist
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import Image, PointCloud2

    from roleswitch_msgs.msg import Role, Triggers
    from roleswitch_robot.core.policy import load_policy
    from roleswitch_robot.core.states import parse_state
    from roleswitch_sim.vision.camera_model import CameraModel
    from roleswitch_sim.vision.render import Pole

    node = rclpy.create_node("stand_in_driver", context=rclpy_context)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    model = CameraModel(blur_sigma=1.0, bayer=True, noise_sigma=3.0, jpeg_quality=80, distortion_k1=-0.12)
    driver = Driver(node, model)
    triggers: list[Triggers] = []
    roles: list[Role] = []
    cmds: list[tuple[float, float, float]] = []
    node.create_subscription(Triggers, "/robot1/triggers", triggers.append, 10)
    from roleswitch_robot.ros.convert import ROLE_QOS
    node.create_subscription(Role, "/robot1/role", roles.append, ROLE_QOS)   # late match: still the first one
    node.create_subscription(Twist, "/robot1/cmd_vel", lambda m: cmds.append((time.monotonic(), m.linear.x, m.angular.z)), 50)

    def spin(seconds: float, until=None) -> bool:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.02)
            if until is not None and until():
                return True
        return until() if until is not None else True

    proc = subprocess.Popen(["bash", str(ROBOT_SH), "--ns", "/robot1", "--index", "1", "--policy", str(POLICY)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True,
                            env=os.environ.copy())
    pids: list[int] = []
    try:
        line = proc.stdout.readline()
        pids = [int(p) for p in re.search(r"PIDs ([\d ]+)\)", line).group(1).split()]
        assert len(pids) == 4, line
        # enemy 2 m ahead: Detect_Enemy and Is_Invasion (safety margin 3 m)
        driver.poles = [Pole("ENEMY", 2.0, 0.0)]
        assert spin(60, lambda: triggers and triggers[-1].detect_enemy and triggers[-1].is_invasion), \
            triggers[-1:] or "no triggers"
        assert spin(3)
        near = triggers[-20:]
        assert all(t.detect_enemy and t.is_invasion for t in near), [(t.detect_enemy, t.is_invasion) for t in near]
        # 10 m ahead: Detect_Enemy only
        driver.poles = [Pole("ENEMY", 10.0, 0.3)]
        assert spin(5, lambda: triggers[-1].detect_enemy and not triggers[-1].is_invasion)
        spin(2)
        far = triggers[-15:]
        assert sum(t.detect_enemy and not t.is_invasion for t in far) >= 14, [(t.detect_enemy, t.is_invasion) for t in far]
        # every decision, the first included, is the loaded policy's greedy choice (learning
        # off): the role chosen when the learner is consulted is the argmax of the state it
        # was consulted in (the triggers and the role held until then: FORAGER, the start
        # role, for the first); between consultations the role is held
        q, _ = load_policy(POLICY)
        assert roles, "no role published"
        assert roles[0].reason == "start", [(r.role_name, r.reason) for r in roles[:5]]
        consulted = 0
        held = "FORAGER"
        for r in roles:
            assert not r.explored, r
            if r.role_name not in ROLES:
                continue
            if r.reason:
                consulted += 1
                s = parse_state(r.state_name)
                assert r.state_name.endswith("/" + held), (r.state_name, held)
                assert r.role == int(np.argmax(q[s])), (r.state_name, r.role_name, r.reason)
            else:
                assert r.role_name == held, (held, r.role_name)
            held = r.role_name
        assert consulted >= 2, [(r.role_name, r.reason, r.state_name) for r in roles if r.reason]   # start (the enemy may already be in view), then 10 m
        # cmd_vel flows at >= 10 Hz
        t1 = time.monotonic()
        rate = sum(1 for t, _, _ in cmds if t > t1 - 3.0) / 3.0
        assert rate >= 9.5, rate
        # malformed driver messages: a NaN pose, a wrong encoding, a short point cloud
        from nav_msgs.msg import Odometry
        bad_pose = Odometry()
        bad_pose.pose.pose.position.x = math.nan
        bad_img = Image(height=240, width=320, encoding="mono16", step=640, data=bytes(10))
        bad_cloud = PointCloud2(height=1, width=16, point_step=12, row_step=192, data=bytes(7))
        for _ in range(5):
            driver.p_pose.publish(bad_pose)
            driver.p_image.publish(bad_img)
            driver.p_sonar.publish(bad_cloud)
            spin(0.1)
        n = len(triggers)
        assert spin(3, lambda: len(triggers) > n + 5), "the nodes stopped answering after malformed messages"
        assert all(open(f"/proc/{pid}/stat").read().split()[2] != "Z" for pid in pids)
        # stale perception: the camera stops; within 0.5 s (+ one 10 Hz period) every cmd_vel is zero
        driver.camera_on = False
        t_stop = time.monotonic()
        spin(2.0)
        late = [(v, w) for t, v, w in cmds if t > t_stop + 0.6]
        assert late and all(v == 0.0 and w == 0.0 for v, w in late), late[:5]
    finally:
        end_script(proc, pids, interrupt_first=15)
        node.destroy_node()


@requires_ros
def test_learning_on_the_robot_checkpoints_marks_trials_and_resumes_after_kill_9(rclpy_context, tmp_path):
    """robot.sh --learning true --save F on the stand-in drivers: the table
    changes in the states it visits, is checkpointed every N decisions, the operator's
    trial_end starts the next trial (checkpointed), and after kill -9 of role_selector the
    same command resumes from F having lost at most N decisions."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import Empty

    from roleswitch_msgs.msg import Role
    from roleswitch_robot.core import qlearner as ql
    from roleswitch_robot.core import rng
    from roleswitch_robot.core.params import RobotParams
    from roleswitch_robot.core.policy import load_policy
    from roleswitch_robot.core.states import N_STATES, parse_state
    from roleswitch_robot.ros.convert import ROLE_QOS
    from roleswitch_sim.vision.camera_model import CameraModel
    from roleswitch_sim.vision.render import Pole

    every = 3
    node = rclpy.create_node("stand_in_driver", context=rclpy_context)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    driver = Driver(node, CameraModel())
    roles: list[Role] = []
    node.create_subscription(Role, "/robot1/role", roles.append, ROLE_QOS)
    p_trial_end = node.create_publisher(Empty, "/trial_end", 10)
    save = tmp_path / "robot1_learned.yaml"
    cmd = ["bash", str(ROBOT_SH), "--ns", "/robot1", "--index", "1", "--learning", "true", "--save", str(save),
           "--checkpoint-every", str(every)]

    def consulted() -> list[Role]:
        return [r for r in roles if r.reason]

    def learner() -> dict:
        return load_policy(save)[1]["learner"] if save.exists() else {}

    def drive_until(seconds: float, until) -> bool:
        """Show and hide an enemy 2 m ahead every second (its triggers change: decisions)."""
        end, k = time.monotonic() + seconds, 0
        while time.monotonic() < end:
            driver.poles = [Pole("ENEMY", 2.0, 0.0)] if (k // 50) % 2 == 0 else []
            ex.spin_once(timeout_sec=0.02)
            k += 1
            if until():
                return True
        return False

    procs, pids, every_pid = [], [], []
    try:
        procs.append(subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                      start_new_session=True))
        pids = [int(p) for p in re.search(r"PIDs ([\d ]+)\)", procs[0].stdout.readline()).group(1).split()]
        every_pid += pids
        assert drive_until(90, lambda: learner().get("decisions", 0) >= 2 * every), (len(consulted()), learner())
        p_trial_end.publish(Empty())                      # the operator's key T
        assert drive_until(20, lambda: learner().get("next_trial") == 1), learner()
        n_at_mark = learner()["decisions"]
        assert drive_until(60, lambda: learner().get("decisions", 0) >= n_at_mark + 2 * every), learner()
        os.kill(pids[2], 9)                               # role_selector (robot.sh's third)
        made = len(consulted())
        ck = learner()
        assert ck["next_trial"] == 1 and made - ck["decisions"] <= every, (made, ck)
        # the table moved in the states it visited, away from the fresh table of its stream
        q, _ = load_policy(save)
        q0 = np.zeros((N_STATES, 3))
        ql.init_q(q0, RobotParams().array(), rng.stream_states(1, [rng.robot_key(0, 0)]), 0)
        visited = {parse_state(r.state_name) for r in consulted()}
        assert any(not np.array_equal(q[s], q0[s]) for s in visited), visited
        end_script(procs[0], pids)
        # the same command again: it resumes from the checkpoint and says so
        procs.append(subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                      start_new_session=True))
        first = procs[1].stdout.readline()
        assert "exists: resuming from it" in first, first
        line = procs[1].stdout.readline()
        pids = [int(p) for p in re.search(r"PIDs ([\d ]+)\)", line).group(1).split()]
        every_pid += pids
        import select
        deadline, said, fd = time.monotonic() + 60, "", procs[1].stdout.fileno()
        while "resuming from checkpoint" not in said and time.monotonic() < deadline:
            if select.select([fd], [], [], 0.2)[0]:
                said += os.read(fd, 65536).decode(errors="replace")
        assert f"trial 1, {ck['decisions']} decisions" in said, said[-2000:]
    finally:
        for proc in procs:
            end_script(proc, every_pid, interrupt_first=10)
        node.destroy_node()
