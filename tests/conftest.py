"""Test environment: discovery on loopback, a test-unique ROS domain, helpers to run nodes.

Set before anything imports rclpy, so every node this test session creates or spawns
stays on this machine and on its own domain.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
try:   # from the install space when scripts/env.sh is sourced: the path node processes use too,
    import roleswitch_sim  # noqa: F401  (numba keys its cache on a module's path: one path, one compile)
except ImportError:
    for pkg in ("roleswitch_robot", "roleswitch_sim"):
        p = str(ROOT / "ros_ws" / "src" / pkg)
        if p not in sys.path:
            sys.path.insert(0, p)


def _test_domain() -> int:
    """This test process's ROS domain: 101..200, away from the default 0 and from other test
    sessions on this machine; under pytest-xdist (-n N) each worker has its own."""
    worker = os.environ.get("PYTEST_XDIST_WORKER", "")         # "gw0", "gw1", ...
    n = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    index = int(worker[2:]) if worker.startswith("gw") else 0
    if "ROLESWITCH_TEST_DOMAIN_ID" in os.environ:
        return int(os.environ["ROLESWITCH_TEST_DOMAIN_ID"]) + index
    session = os.getppid() if worker else os.getpid()          # a worker's parent is the session
    return 101 + (session % (100 // n)) * n + index


os.environ["ROS_DOMAIN_ID"] = str(_test_domain())
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)
os.environ.setdefault("NUMBA_CACHE_DIR", str(ROOT / ".cache" / "numba"))
os.environ.setdefault("PYTHONUNBUFFERED", "1")
from roleswitch_robot.compile_setup import set_up  # noqa: E402  (after NUMBA_CACHE_DIR is set)

set_up()      # the compiled code cached, the inliner without its copies: as every entry point makes it

RS_RUN = ROOT / "scripts" / "rs-run"

# A shell that starts pytest in the background (`make test &`, some CI runners) hands it
# SIGINT ignored, and children inherit that: nodes would then ignore the tests' Ctrl-C and
# bash could not trap it in sim.sh. A terminal's Ctrl-C is what the tests mean, so restore it.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


def ros_available() -> bool:
    try:
        import rclpy  # noqa: F401

        import roleswitch_msgs.msg  # noqa: F401
    except ImportError:
        return False
    return True


requires_ros = pytest.mark.skipif(not ros_available(), reason="ROS workspace not built/sourced (run scripts/test.sh)")


# The files whose tests run longest start first, so that the run does not end on one worker
# while the others idle: the behaviour probes of every committed row (2 min on a fresh clone,
# whose version cache is empty), then node graphs and trainings (10-40 s each).
SLOW_FILES = ("test_experiments.py", "test_twin.py", "test_graph.py", "test_hardware_path.py",
              "test_palette_calibration.py", "test_operator.py")
SLOW_TESTS = ("test_the_committed_results_are_of_todays_engine", "test_triggers_from_images_agree_with_geometric_triggers",
              "test_all_quick_outputs_pass_the_schema_and_resume",
              "test_a_training_killed_mid_trial_resumes_from_its_checkpoint_to_the_same_tables")


def pytest_collection_modifyitems(session, config, items) -> None:
    """The slowest tests of a fresh clone first (SLOW_TESTS), then the longest files
    (SLOW_FILES order), then the rest as collected; a stable sort, the same on every
    xdist worker."""
    first = {name: k for k, name in enumerate(SLOW_TESTS)}
    rank = {name: k for k, name in enumerate(SLOW_FILES)}
    items.sort(key=lambda item: (first.get(item.originalname, len(SLOW_TESTS)),
                                 rank.get(item.path.name, len(SLOW_FILES))))


class Processes:
    """Spawns node processes in their own process groups and ends exactly those."""

    def __init__(self) -> None:
        self.procs: list[subprocess.Popen] = []

    def run(self, package: str, executable: str, *args: str, namespace: str | None = None,
            params: dict | None = None, log: Path | None = None) -> subprocess.Popen:
        cmd = [sys.executable, str(RS_RUN), package, executable, *args]
        ros_args = []
        if namespace:
            ros_args += ["-r", f"__ns:={namespace}"]
        for k, v in (params or {}).items():
            ros_args += ["-p", f"{k}:={v}"]
        if ros_args:
            cmd += ["--ros-args", *ros_args]
        out = open(log, "w") if log else subprocess.DEVNULL
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, start_new_session=True,
                                env=os.environ.copy())
        self.procs.append(proc)
        return proc

    def stop(self, proc: subprocess.Popen, timeout: float = 5.0) -> int:
        if proc.poll() is None:
            t0 = time.monotonic()
            os.killpg(proc.pid, signal.SIGINT)
            try:
                proc.wait(timeout)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
                print(f"Processes.stop: {' '.join(map(str, proc.args[2:4]))} ignored SIGINT for {timeout} s: killed")
            if time.monotonic() - t0 > 1.0:
                print(f"Processes.stop: {' '.join(map(str, proc.args[2:4]))} took {time.monotonic() - t0:.1f} s")
        return proc.returncode

    def stop_all(self) -> None:
        for p in reversed(self.procs):
            self.stop(p)
        self.procs.clear()


def end_script(proc: subprocess.Popen, pids: list[int], interrupt_first: float = 0.0) -> None:
    """End a bring-up script we started (its own process group) and the nodes it started
    in their own groups (setsid), by PID: Ctrl-C first when interrupt_first > 0 (seconds to
    wait), then SIGKILL for whatever is left."""
    if proc.poll() is None and interrupt_first > 0:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(interrupt_first)
        except subprocess.TimeoutExpired:
            pass
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    for pid in pids:
        try:
            os.killpg(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


@pytest.fixture
def processes():
    procs = Processes()
    yield procs
    procs.stop_all()


@pytest.fixture
def rclpy_context():
    import rclpy
    from rclpy.context import Context
    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    destroy_nodes_of(ctx)
    rclpy.try_shutdown(context=ctx)


def destroy_nodes_of(ctx) -> None:
    """Destroy every node of `ctx` that a test left to the collector, before the context
    shuts down: a node finalised by a later collection, its context gone, hangs the pytest
    worker for good inside FastDDS (seen: rcl_service_fini of a parameter service waiting
    in TimedEvent's destructor, mid-import in a later test). Destroying twice is harmless."""
    import gc

    from rclpy.node import Node
    gc.collect()
    for obj in gc.get_objects():
        # type(), not isinstance(): a dead weakref.proxy among the objects raises on isinstance
        if issubclass(type(obj), Node) and obj.context is ctx:
            obj.destroy_node()


def spin_until(node, predicate, timeout: float, executor=None) -> bool:
    """Spin `node` until predicate() is true or timeout [s] passes."""
    import rclpy
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if executor is not None:
            executor.spin_once(timeout_sec=0.05)
        else:
            rclpy.spin_once(node, timeout_sec=0.05)
        if predicate():
            return True
    return predicate()


_MAINS_DRIVER = r'''
import json, os, sys, tempfile, traceback
from importlib.metadata import entry_points
eps = {e.name: e for e in entry_points(group="console_scripts")}
report = os.fdopen(os.dup(1), "w")
out = []
for executable, args, cwd in json.loads(sys.argv[1]):
    os.chdir(cwd)
    sys.argv = [executable, *args]
    with tempfile.TemporaryFile("w+") as err, tempfile.TemporaryFile("w+") as std:
        saved = os.dup(1), os.dup(2)
        os.dup2(std.fileno(), 1)
        os.dup2(err.fileno(), 2)
        rc = 0
        try:
            eps[executable].load()()
        except SystemExit as e:
            if isinstance(e.code, str):
                print(e.code, file=sys.stderr)
            rc = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
        except BaseException:
            traceback.print_exc()
            rc = 1
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
        err.seek(0)
        std.seek(0)
        out.append([rc, err.read(), std.read()])
report.write(json.dumps(out) + "\n")
report.close()
'''


def run_mains(cases: list[tuple[str, list[str], Path]], timeout: float = 300.0) -> list[tuple[int, str, str]]:
    """Each (executable, arguments, working folder) run by its console-script main, one
    after another in one Python process (what `ros2 run` runs, without a process start
    each): [(exit status, stderr, stdout)]. For mains that end by themselves (bad input)."""
    import json
    proc = subprocess.run([sys.executable, "-c", _MAINS_DRIVER, json.dumps([[e, a, str(c)] for e, a, c in cases])],
                          capture_output=True, text=True, timeout=timeout, env=os.environ.copy(),
                          stdin=subprocess.DEVNULL)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return [tuple(r) for r in json.loads(proc.stdout.strip().splitlines()[-1])]
