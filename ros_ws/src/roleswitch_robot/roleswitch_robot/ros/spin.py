"""The Jazzy start/stop idiom shared by every roleswitch node."""
from __future__ import annotations

import gc
import os
import signal
from collections.abc import Callable, Sequence

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

# ROLESWITCH_EXECUTOR: which rclpy executor every roleswitch process spins. "events" (the
# default) is rclpy's EventsExecutor (rclpy.experimental, C++), which keeps its wait set
# between wake-ups: a composed robot process at 10 Hz takes about half the CPU of one
# spun by "single", rclpy's SingleThreadedExecutor, which rebuilds it in Python at every
# wake-up (docs/PERFORMANCE.md §4). Both run the same graph: the suite passes with either.
EXECUTORS = ("single", "events")


def executor_name() -> str:
    """ROLESWITCH_EXECUTOR, checked: one of EXECUTORS ("events" when unset or empty)."""
    name = os.environ.get("ROLESWITCH_EXECUTOR") or "events"
    if name not in EXECUTORS:
        raise SystemExit(f"ROLESWITCH_EXECUTOR must be one of {', '.join(EXECUTORS)}, got {name!r}")
    return name


def spin(executor: Executor, name: str) -> None:
    """Spin until the context goes down. The EventsExecutor of this rclpy (7.1.5) serves
    no timer from spin() (measured: a 20 Hz timer never fired in 2 s), so it is spun by
    spin_once, which does; the timeout bounds how long a shutdown waits to be seen."""
    if name == "single":
        executor.spin()
        return
    while rclpy.ok():
        executor.spin_once(timeout_sec=0.5)


def _leave_the_stop_to_rclpy(signum, frame) -> None:
    """SIGINT after rclpy's handler: nothing more to do (see run_nodes)."""


def run_node(make_node: Callable[[], Node], args: list[str] | None = None) -> None:
    """Init rclpy, build the node, spin until Ctrl-C / external shutdown, clean up."""
    run_nodes([make_node], args)


def run_nodes(makers: Sequence[Callable[[], Node]], args: list[str] | None = None) -> None:
    """run_node for several nodes in one process and one executor (`--ros-args` such as
    `-r __ns:=/robot1` and `--params-file` reach every one of them)."""
    # Ctrl-C: rclpy's own handler shuts the context down (spin ends with
    # ExternalShutdownException) and then calls the Python handler it found. Python's
    # default raises KeyboardInterrupt wherever the interpreter happens to be, also inside
    # a finaliser run by the collector, where it is printed as an ignored exception with
    # its traceback; a handler that only returns leaves the stop to rclpy.
    signal.signal(signal.SIGINT, _leave_the_stop_to_rclpy)
    name = executor_name()
    rclpy.init(args=args)
    nodes: list[Node] = []
    if name == "events":
        from rclpy.experimental import EventsExecutor
        executor = EventsExecutor()
    else:
        executor = SingleThreadedExecutor()
    try:
        for make in makers:
            nodes.append(make())
            drop_qos_event_handlers(nodes[-1])
            executor.add_node(nodes[-1])
        # what start-up built (modules, kernels, tables) lives for the whole run: keep it out
        # of the collector's scans, which otherwise stall a callback now and then
        gc.collect()
        gc.freeze()
        spin(executor, name)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if rclpy.ok():
            raise
        # else: a callback (a timer's publish) ran into the context going down: that is shutdown
    finally:
        for node in reversed(nodes):
            on_shutdown = getattr(node, "on_shutdown", None)
            if on_shutdown is not None:
                on_shutdown()
            node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown()


def drop_qos_event_handlers(node: Node) -> None:
    """Remove the default QoS-event handlers (incompatible QoS / type warnings) of every
    publisher and subscription except those on the node's `driver_topics` — the topics
    that meet other people's drivers (camera, sonar, odometry, cmd_vel), where such a
    warning tells a user why nothing arrives. Each handler is a waitable that the rclpy
    executor re-adds to its wait set at every wake-up; on the topics between our own nodes
    (both ends' QoS are ours) they cost CPU and can never fire."""
    keep = {node.resolve_topic_name(t) for t in getattr(node, "driver_topics", ())}
    for entity in (*node.publishers, *node.subscriptions):
        if entity.topic_name in keep:
            continue
        for handler in entity.event_handlers:
            node.remove_waitable(handler)
            handler.destroy()
        entity.event_handlers = []


def log_at(node: Node, level: str, line: str) -> None:
    """Log `line` at `level` ('error', 'warning' or 'info'). One call site per severity:
    rclpy refuses a call site that logs at a severity other than its first one's."""
    if level == "error":
        node.get_logger().error(line)
    elif level == "warning":
        node.get_logger().warning(line)
    else:
        node.get_logger().info(line)


def param_descriptor(description: str = "", live: bool = False) -> ParameterDescriptor:
    """Dynamically typed, so `-p rate_hz:=10` is accepted for a float parameter; the node
    converts with `typed_param`, which names the parameter when the value is wrong.
    Read-only unless `live`: a node reads its parameters once, at start-up, so a
    `ros2 param set` it would ignore is refused instead; a live one has a callback."""
    return ParameterDescriptor(description=description, dynamic_typing=True, read_only=not live)


def typed_param(node: Node, name: str, kind: type, valid: Callable[[object], bool] | None = None,
                expected: str = ""):
    """Parameter `name` as `kind`; a value of the wrong type, or one `valid` refuses (then
    `expected` says what it must be), stops the node with one line naming both."""
    v = node.get_parameter(name).value
    try:
        out = _as(v, kind)
    except (TypeError, ValueError):
        raise SystemExit(f"{node.get_name()}: parameter {name}: expected {kind.__name__}, got {v!r}") from None
    if valid is not None and not valid(out):
        raise SystemExit(f"{node.get_name()}: parameter {name}: expected {expected}, got {v!r}")
    return out


def positive_param(node: Node, name: str, kind: type = float):
    return typed_param(node, name, kind, lambda x: x > 0, "a number > 0")


def core_params(node: Node, make):
    """make() -> a core parameter vector (RobotParams(...).array()); its range error stops
    the node in one line instead of a traceback."""
    try:
        return make()
    except ValueError as e:
        raise SystemExit(f"{node.get_name()}: {e}") from None


def _as(v, kind: type):
    if kind is bool:
        if isinstance(v, str) and v.lower() in ("true", "false"):
            return v.lower() == "true"
        if not isinstance(v, bool):
            raise ValueError
        return v
    if kind in (int, float) and isinstance(v, bool):
        raise ValueError
    if kind is list:
        return list(v) if isinstance(v, (list, tuple)) else [v]
    out = kind(v)
    if kind is float and out != out:
        raise ValueError
    return out
