"""Every node answers a bad parameter with one line naming the parameter and the value,
and a non-zero exit (no traceback). The nodes' mains run one after another in one
process (a process start each would cost more than the checks); one case also runs as
its own process, as the scripts start nodes. world_sim's own cases are in
test_world_sim_parts; role_selector's controller there too."""
from __future__ import annotations

import subprocess
import sys

import pytest

from conftest import RS_RUN, requires_ros, run_mains

CASES = [   # package, executable, parameter, value, what stderr must say
    ("roleswitch_robot", "blob_detector", "palette", "/nonexistent/palette.yaml",
     "blob_detector: parameter palette: /nonexistent/palette.yaml: cannot read"),
    ("roleswitch_robot", "blob_detector", "tilt", "3.0", "blob_detector: parameter tilt: expected an angle in"),
    ("roleswitch_robot", "blob_detector", "mount_height", "high", "blob_detector: parameter mount_height: expected float, got 'high'"),
    ("roleswitch_robot", "blob_detector", "min_width_px", "-2.0", "blob_detector: parameter min_width_px: expected a number >= 0 [px], got -2.0"),
    ("roleswitch_robot", "trigger_node", "safety_margin", "-3.0", "trigger_node: robot parameter safety_margin must be > 0, got -3.0"),
    ("roleswitch_robot", "role_selector", "exploration_rate", "2.0", "role_selector: robot parameter exploration_rate must be in [0, 1], got 2.0"),
    ("roleswitch_robot", "role_selector", "trial", "-1", "role_selector: parameter trial: expected an integer >= 0, got -1"),
    ("roleswitch_robot", "role_selector", "robot_index", "0", "role_selector: parameter robot_index: expected an integer >= 1, got 0"),
    ("roleswitch_robot", "behaviour", "robot_index", "0", "behaviour: parameter robot_index: expected an integer >= 1, got 0"),
    ("roleswitch_robot", "role_selector", "policy", "/nonexistent/p.yaml", "role_selector: /nonexistent/p.yaml: cannot read"),
    ("roleswitch_robot", "behaviour", "cmd_rate", "-1.0", "behaviour: parameter cmd_rate: expected a number > 0, got -1.0"),
    ("roleswitch_robot", "behaviour", "max_speed", "0.0", "behaviour: robot parameter max_speed must be > 0, got 0.0"),
    ("roleswitch_robot", "behaviour", "use_markers", "0.5", "behaviour: robot parameter use_markers must be 0 or 1, got 0.5"),
    ("roleswitch_robot", "robot_stack", "discount", "1.5", "robot parameter discount must be in [0, 1], got 1.5"),
    ("roleswitch_robot", "msg_echo", "qos_depth", "0", "msg_echo: parameter qos_depth: expected an integer > 0, got 0"),
    ("roleswitch_sim", "recorder", "image_rate", "-1.0", "recorder: parameter image_rate: expected a number > 0, got -1.0"),
    ("roleswitch_sim", "recorder", "output", "/proc/nonexistent/x.mcap", "recorder: parameter output: cannot write '/proc/nonexistent/x.mcap'"),
    ("roleswitch_sim", "sim_info", "rate_hz", "x", "sim_info: parameter rate_hz: expected float, got 'x'"),
    ("roleswitch_sim", "operator", "max_turn", "0.0", "operator: parameter max_turn: expected a number > 0, got 0.0"),
]


@pytest.fixture(scope="module")
def answers(tmp_path_factory):
    """Every case's (exit status, stderr, stdout, its working folder), the nodes' mains
    run one after another in one process (conftest.run_mains)."""
    folders = [tmp_path_factory.mktemp(f"{c[1]}-{c[2]}") for c in CASES]
    runs = run_mains([(c[1], ["--ros-args", "-p", f"{c[2]}:={c[3]}"], f) for c, f in zip(CASES, folders)])
    return {(c[1], c[2]): (*r, f) for c, r, f in zip(CASES, runs, folders)}


@requires_ros
@pytest.mark.parametrize("package, executable, param, value, says", CASES,
                         ids=[f"{c[1]}-{c[2]}" for c in CASES])
def test_a_bad_parameter_is_answered_in_one_line(package, executable, param, value, says, answers):
    rc, err, _, folder = answers[(executable, param)]
    assert rc != 0, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and says in lines[0], err
    assert not list(folder.iterdir())            # nothing written (the recorder's default output) on refusal


@requires_ros
def test_a_bad_parameter_through_ros2_run_exits_non_zero_in_one_line(tmp_path):
    """The same answer from a process started as the scripts start nodes (rs_run)."""
    _, executable, param, value, says = CASES[0]
    out = subprocess.run([sys.executable, str(RS_RUN), "roleswitch_robot", executable, "--ros-args", "-p",
                          f"{param}:={value}"], stdin=subprocess.DEVNULL, capture_output=True, text=True,
                         timeout=90, cwd=tmp_path)
    assert out.returncode != 0, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and says in lines[0], out.stderr


@requires_ros
def test_every_robot_parameter_is_a_node_parameter_of_the_same_name_and_range(rclpy_context):
    """RobotParams is the one declaration: each field is a ROS parameter of role_selector,
    behaviour or trigger_node under its own name, with its default and its range (the
    descriptor's additional_constraints); a flag may be a ROS bool."""
    import dataclasses
    import inspect

    from roleswitch_robot.core.params import FLAGS, RobotParams, valid_range
    from roleswitch_robot.nodes import behaviour, role_selector, trigger_node

    defaults = RobotParams()
    seen: dict[str, list[str]] = {}
    for module, cls in ((role_selector, role_selector.RoleSelector), (behaviour, behaviour.Behaviour),
                        (trigger_node, trigger_node.TriggerNode)):
        node = cls(context=rclpy_context)
        try:
            for f in dataclasses.fields(RobotParams):
                if not node.has_parameter(f.name):
                    continue
                seen.setdefault(f.name, []).append(node.get_name())
                desc = node.describe_parameter(f.name)
                value = node.get_parameter(f.name).value
                assert desc.additional_constraints == valid_range(f.name), (node.get_name(), f.name)
                want = getattr(defaults, f.name)
                assert (value == bool(want) if isinstance(value, bool) and f.name in FLAGS
                        else value == float(want)), (node.get_name(), f.name, value)
        finally:
            node.destroy_node()
        # none declared by hand: no declare_parameter call names a RobotParams field
        src = inspect.getsource(module)
        by_hand = [f.name for f in dataclasses.fields(RobotParams) if f'declare_parameter("{f.name}"' in src]
        assert not by_hand, f"{module.__name__} declares {by_hand} by hand"
    missing = [f.name for f in dataclasses.fields(RobotParams) if f.name not in seen]
    assert not missing, f"robot parameters no node declares: {missing}"
    assert seen["detect_range"] == ["behaviour", "trigger_node"] and seen["learning"] == ["role_selector"]


@requires_ros
def test_an_unknown_executor_is_named_in_one_line(monkeypatch):
    from roleswitch_robot.ros.spin import executor_name
    monkeypatch.setenv("ROLESWITCH_EXECUTOR", "multi")
    with pytest.raises(SystemExit, match="ROLESWITCH_EXECUTOR must be one of single, events, got 'multi'"):
        executor_name()
    monkeypatch.setenv("ROLESWITCH_EXECUTOR", "")
    assert executor_name() == "events"
    monkeypatch.setenv("ROLESWITCH_EXECUTOR", "single")
    assert executor_name() == "single"
