"""/diagnostics for the roleswitch nodes (diagnostic_msgs, as diagnostic_aggregator and
rqt_robot_monitor / Foxglove read them): one status per node, once a second."""
from __future__ import annotations

import time
from collections.abc import Callable

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR
PERIOD = 1.0   # [s]


def status(name: str, hardware_id: str, level: bytes, message: str, values: dict) -> DiagnosticStatus:
    s = DiagnosticStatus()
    s.name, s.hardware_id, s.level, s.message = name, hardware_id, level, message
    s.values = [KeyValue(key=k, value=f"{v:.4g}" if isinstance(v, float) else str(v)) for k, v in values.items()]
    return s


class Rate:
    """Events per second over the last window (a cmd_vel rate, an iteration rate)."""

    def __init__(self, window: float = 3.0) -> None:
        self.window, self.times = window, []

    def tick(self, now: float | None = None) -> None:
        self.times.append(time.monotonic() if now is None else now)

    def per_second(self, now: float | None = None) -> float:
        now = time.monotonic() if now is None else now
        self.times = [t for t in self.times if now - t <= self.window]
        return len(self.times) / self.window


def publish_diagnostics(node: Node, report: Callable[[], tuple[bytes, str, dict]]) -> None:
    """Every PERIOD s, publish node's status on /diagnostics: report() gives (level,
    message, key values); the status is named after the node's full name."""
    pub = node.create_publisher(DiagnosticArray, "/diagnostics", 10)
    name = node.get_fully_qualified_name()
    hw = node.get_namespace().strip("/") or "world"

    def tick() -> None:
        level, message, values = report()
        arr = DiagnosticArray()
        arr.header.stamp = node.get_clock().now().to_msg()
        arr.status = [status(name, hw, level, message, values)]
        pub.publish(arr)
    node.create_timer(PERIOD, tick)
