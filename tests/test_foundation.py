"""Foundation: environment, launcher, setup idempotency, message round trips."""
from __future__ import annotations

import os
import subprocess
import sys
import time

from conftest import ROOT, RS_RUN, requires_ros, spin_until


def test_discovery_stays_on_loopback_in_tests():
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert "ROS_LOCALHOST_ONLY" not in os.environ
    domain = int(os.environ["ROS_DOMAIN_ID"])
    assert domain != 0 and 0 < domain <= 232


def _env_after_sourcing(pre: str) -> str:
    script = f"{pre} source {ROOT}/scripts/env.sh && echo \"$ROS_AUTOMATIC_DISCOVERY_RANGE|${{ROS_LOCALHOST_ONLY-unset}}\""
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_AUTOMATIC_DISCOVERY_RANGE",)}
    return subprocess.run(["bash", "-c", script], capture_output=True, text=True, env=env, check=True).stdout.strip()


def test_env_sh_defaults_to_localhost_and_unsets_localhost_only():
    assert _env_after_sourcing("export ROS_LOCALHOST_ONLY=1;") == "LOCALHOST|unset"


def test_env_sh_keeps_a_user_override():
    assert _env_after_sourcing("export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET;") == "SUBNET|unset"


def _snapshot() -> dict[str, float]:
    """mtimes of the install space's files; not Python's bytecode caches, which any test's
    node writes there on a first import (the other pytest worker's, in the same seconds)."""
    snap = {}
    for base in (ROOT / "ros_ws" / "install", ROOT / ".venv" / "share"):
        for dirpath, dirs, files in os.walk(base):
            dirs[:] = [d for d in dirs if d != "__pycache__"]
            for f in files:
                p = os.path.join(dirpath, f)
                snap[p] = os.lstat(p).st_mtime_ns
    return snap


@requires_ros
def test_setup_second_run_changes_nothing():
    before = _snapshot()
    t0 = time.monotonic()
    out = subprocess.run(["bash", str(ROOT / "scripts" / "setup.sh")], capture_output=True, text=True, check=True).stdout
    elapsed = time.monotonic() - t0
    assert "dependencies up to date" in out
    assert "workspace up to date" in out
    assert "CMake fix-up: nothing to do" in out
    assert _snapshot() == before
    assert elapsed < 30, f"second setup run took {elapsed:.1f} s"


def _rs_run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(RS_RUN), *args], capture_output=True, text=True, timeout=30)


@requires_ros
def test_launcher_unknown_package_fails_clearly():
    r = _rs_run("no_such_pkg", "x")
    assert r.returncode == 2
    assert "package 'no_such_pkg' not found" in r.stderr


@requires_ros
def test_launcher_unknown_executable_fails_clearly_and_lists_the_known_ones():
    r = _rs_run("roleswitch_robot", "no_such_exe")
    assert r.returncode == 2
    assert "no executable 'no_such_exe'" in r.stderr and "msg_echo" in r.stderr


@requires_ros
def test_launcher_forwards_ros_args_namespace_and_params(processes, tmp_path):
    log = tmp_path / "sim_info.log"
    proc = processes.run("roleswitch_sim", "sim_info", namespace="/robot1",
                         params={"map": "map3", "rate_hz": 5.0}, log=log)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and "namespace=" not in log.read_text():
        time.sleep(0.1)
    assert proc.poll() is None
    assert processes.stop(proc) == 0, log.read_text()
    text = log.read_text()
    assert "namespace=/robot1 map=map3 rate_hz=5.0" in text
    assert "Traceback" not in text


def _fill(msg, seed: int = 1):
    """Give every field of a message a non-default value (recursively)."""
    k = seed
    for name, typ in msg.get_fields_and_field_types().items():
        k += 1
        if typ == "string":
            setattr(msg, name, f"{name}-{k}")
        elif typ == "boolean":
            setattr(msg, name, True)
        elif typ in ("float", "double"):
            setattr(msg, name, 0.25 * k)
        elif typ.startswith(("uint", "int", "octet")):
            setattr(msg, name, k % 200)
        elif typ.startswith("sequence<"):
            inner = typ[len("sequence<"):-1]
            if inner == "string":
                setattr(msg, name, [f"a{k}", f"b{k}"])
            elif inner.startswith(("uint", "int")):
                setattr(msg, name, [k % 7, (k + 1) % 7])
            else:
                elem_type = type(getattr(msg, name)).__name__  # list
                assert elem_type == "list"
                sub = _message_class(inner)
                setattr(msg, name, [_fill(sub(), k), _fill(sub(), k + 10)])
        else:
            _fill(getattr(msg, name), k)
    return msg


def _message_class(type_name: str):
    import importlib
    pkg, _, cls = type_name.partition("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), cls)


@requires_ros
def test_every_message_type_round_trips_between_namespaces(processes, rclpy_context):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from roleswitch_robot.nodes.msg_echo import MESSAGE_TYPES, topic_of

    processes.run("roleswitch_robot", "msg_echo", namespace="/robot2")
    node = Node("roundtrip", namespace="/robot1", context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(node)
    sent = {t: _fill(t()) for t in MESSAGE_TYPES}
    received: dict[type, object] = {}
    pubs = {}
    for t in MESSAGE_TYPES:
        pubs[t] = node.create_publisher(t, f"/robot2/in/{topic_of(t)}", 10)
        node.create_subscription(t, f"/robot2/out/{topic_of(t)}", lambda m, t=t: received.setdefault(t, m), 10)
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and len(received) < len(MESSAGE_TYPES):
            for t, pub in pubs.items():
                if t not in received:
                    pub.publish(sent[t])
            spin_until(node, lambda: False, 0.2, executor)
        missing = [t.__name__ for t in MESSAGE_TYPES if t not in received]
        assert not missing, f"no echo for {missing}"
        for t in MESSAGE_TYPES:
            assert received[t] == sent[t], t.__name__
        # Nothing leaked into /robot1: the echo node only answers in its own namespace.
        names = {n for n, _ in node.get_topic_names_and_types()}
        assert not any(n.startswith("/robot1/out/") for n in names)
    finally:
        executor.shutdown()
        node.destroy_node()
    assert rclpy.ok(context=rclpy_context)


def test_demo_never_deletes_a_folder_it_did_not_write(tmp_path):
    mine = tmp_path / "thesis"
    mine.mkdir()
    (mine / "chapter1.tex").write_text("precious")
    out = subprocess.run(["bash", str(ROOT / "scripts" / "demo.sh"), "--out", str(mine)], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 2 and "not deleting it" in out.stderr, out.stderr
    assert (mine / "chapter1.tex").read_text() == "precious"
