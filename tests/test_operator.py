"""The operator console: its keys and status line (no ROS), then the console itself driven
through a pseudo-terminal against a running world_sim."""
from __future__ import annotations

import fcntl
import os
import select
import signal
import subprocess
import sys
import termios
import time

import pytest
import yaml

from conftest import ROOT, RS_RUN, requires_ros, spin_until
from roleswitch_sim.nodes.operator_keys import RobotView, Teleop, status_line

LAB_YAML = ROOT / "ros_ws" / "src" / "roleswitch_sim" / "roleswitch_sim" / "maps" / "lab.yaml"


def test_motion_keys_hold_a_command_and_speed_keys_scale_it_up_to_the_limits():
    t = Teleop(speed=0.2, turn=1.0, max_speed=0.3, max_turn=3.0)
    assert t.command() == (0.0, 0.0) and not t.moved
    assert t.press("i") == "moved" and t.command() == (0.2, 0.0) and t.moved
    assert t.press("u") == "moved" and t.command() == (0.2, 1.0)
    t.press(",")
    assert t.command() == (-0.2, 0.0)
    assert t.press("q") == "speed"
    assert t.command() == pytest.approx((-0.22, 0.0))
    for _ in range(20):
        t.press("w")              # linear only, clamped at max_speed
    assert t.speed == pytest.approx(0.3) and t.turn == pytest.approx(1.1)
    t.press("c")
    assert t.turn == pytest.approx(1.0)
    t.press("k")
    assert t.command() == (0.0, 0.0)
    assert (t.press("p"), t.press("R"), t.press("?"), t.press("r")) == ("toggle_pole", "reset", "help", None)


def test_status_line_names_iteration_mines_enemy_pole_and_each_robot():
    world = {"iteration": 1234, "mines_left": 3, "mines_total": 4, "enemy_active": True, "enemy_x": 2.04,
             "enemy_y": 1.0, "dead_pole": True, "finished": False, "cleared": False}
    robots = {"robot10": RobotView(0, "SOLDIER", "INTERCEPT"), "robot2": RobotView(1, "", ""),
              "robot1": RobotView(0, "FORAGER", "EXPLORE")}
    line = status_line(world, robots, Teleop(), 400)
    assert line.startswith("it 1234 | mines 3/4 left | enemy in the arena (2.0,1.0) | pole up")
    # robots in natural order, dead ones with their cause
    assert "robot1 FORAGER/EXPLORE | robot2 KILLED | robot10 SOLDIER/INTERCEPT" in line
    assert status_line(None, {}, Teleop(), 400).startswith("no /world_status")
    assert len(status_line(world, robots, Teleop(), 40)) == 40


class Console:
    """The console as a user runs it: its own session, the pty as its controlling
    terminal (so a typed Ctrl-C is a SIGINT to it)."""

    def __init__(self, *ros_args: str) -> None:
        self.master, self.slave = os.openpty()
        fcntl.ioctl(self.slave, termios.TIOCSWINSZ, (24).to_bytes(2, "little") + (200).to_bytes(2, "little") + b"\0" * 4)
        self.cooked = termios.tcgetattr(self.slave)
        slave = self.slave
        self.proc = subprocess.Popen(
            [sys.executable, str(RS_RUN), "roleswitch_sim", "operator", "--ros-args", *ros_args],
            stdin=slave, stdout=slave, stderr=slave, start_new_session=True, env=os.environ.copy(),
            preexec_fn=lambda: fcntl.ioctl(0, termios.TIOCSCTTY, 0))
        self.text = ""

    def read(self, seconds: float = 0.2) -> str:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            if select.select([self.master], [], [], 0.05)[0]:
                try:
                    self.text += os.read(self.master, 65536).decode("utf-8", "replace")
                except OSError:
                    break
        return self.text

    def wait_for(self, needle: str, timeout: float, since: int = 0) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if needle in self.read(0.1)[since:]:
                return True
        return False

    def type(self, keys: str) -> None:
        os.write(self.master, keys.encode())

    def close(self) -> None:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGINT)
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        for fd in (self.master, self.slave):
            try:
                os.close(fd)
            except OSError:
                pass


@requires_ros
def test_the_console_drives_the_enemy_toggles_the_pole_resets_and_quits_cleanly(processes, rclpy_context, tmp_path):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from roleswitch_msgs.msg import WorldStatus
    assert yaml.safe_load(LAB_YAML.read_text())["enemy"]["first_wait"] >= 100   # the script's wait, ignored
    processes.run("roleswitch_sim", "world_sim", params={
        "map": "lab", "robots": 1, "mode": "realtime", "rate_hz": 10.0, "enemy": "teleop",
        "startup_timeout": 0.5, "camera_participants": False}, log=tmp_path / "world_sim.log")
    node = rclpy.create_node("operator_test_observer", context=rclpy_context)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    last: list[WorldStatus] = []
    node.create_subscription(WorldStatus, "/world_status", lambda m: last.append(m), 10)
    assert spin_until(node, lambda: last and last[-1].iteration > 20, 60, ex), \
        "world_sim never ran: " + (tmp_path / "world_sim.log").read_text()[-2000:]
    assert last[-1].enemy_active                         # the operator's from the first second
    console = Console()
    try:
        assert console.wait_for("mines 4/4 left", 60), console.text[-2000:]
        assert "robot1" in console.text and "u i o" in console.text          # status line and help
        x0 = last[-1].enemy_pose.x
        console.type(",")                                                    # back: heading 0 -> -x
        spin_until(node, lambda: False, 1.5, ex)
        console.type("k")
        spin_until(node, lambda: False, 0.5, ex)
        x1 = last[-1].enemy_pose.x
        assert 0.2 < x0 - x1 < 0.2 * 2.2, (x0, x1)        # 0.2 m/s for ~1.5 s of sim time (10 Hz = real time)
        spin_until(node, lambda: False, 0.6, ex)
        assert last[-1].enemy_pose.x == pytest.approx(x1, abs=0.02)          # stopped by k
        console.type("E")                                                    # out of the arena
        assert spin_until(node, lambda: not last[-1].enemy_active, 10, ex), console.text[-1000:]
        assert console.wait_for("enemy out of the arena at", 10), console.text[-1000:]
        console.type(",")                                                    # carried while hidden
        assert console.wait_for("it moves, unseen and harmless (E puts it back)", 10), console.text[-1000:]
        spin_until(node, lambda: False, 1.0, ex)
        console.type("k")
        spin_until(node, lambda: False, 0.5, ex)
        assert last[-1].enemy_pose.x < x1 - 0.1 and not last[-1].enemy_active
        console.type("E")                                                    # back in, where it stands
        assert spin_until(node, lambda: last[-1].enemy_active, 10, ex), console.text[-1000:]
        assert console.wait_for("enemy in the arena at", 10)
        assert not last[-1].dead_pole
        console.type("p")
        assert spin_until(node, lambda: last[-1].dead_pole, 10, ex), console.text[-1000:]
        assert (last[-1].dead_pole_position.x, last[-1].dead_pole_position.y) == pytest.approx((2.4, 3.2))
        assert console.wait_for("pole up", 10)
        assert "dead-robot pole placed at (2.40, 3.20)" in console.text
        console.type("p")
        assert spin_until(node, lambda: not last[-1].dead_pole, 10, ex)
        before = last[-1].iteration
        console.type("R")
        assert spin_until(node, lambda: last[-1].iteration < before - 5, 10, ex)
        assert console.wait_for("world reset", 10)
        console.type("\x03")                                                 # Ctrl-C, as typed
        assert console.proc.wait(10) == 0, console.read()[-2000:]
        restored = termios.tcgetattr(console.slave)
        assert restored[3] & (termios.ICANON | termios.ECHO) == termios.ICANON | termios.ECHO
        assert "Traceback" not in console.read()
    finally:
        console.close()
        node.destroy_node()


@requires_ros
@pytest.mark.parametrize("param, value, says", [
    ("speed", "-1.0", "operator: parameter speed: expected a number > 0, got -1.0"),
    ("pole_x", "1.0", "operator: parameters pole_x, pole_y: give both or neither, got 1.0, -1.0"),
    ("rate_hz", "fast", "operator: parameter rate_hz: expected float, got 'fast'"),
])
def test_the_console_refuses_a_bad_parameter_in_one_line(param, value, says):
    out = subprocess.run([sys.executable, str(RS_RUN), "roleswitch_sim", "operator", "--ros-args", "-p",
                          f"{param}:={value}"], stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=60)
    assert out.returncode != 0
    assert says in out.stderr and "Traceback" not in out.stderr, out.stderr
    assert len(out.stderr.strip().splitlines()) == 1, out.stderr
