"""sim_info: publish a WorldStatus heartbeat with the configured map name.

Proves the sim package's path end to end (parameters, namespace, a project message) and
is a quick way to see that discovery works: `world_status` ticks at `rate_hz`.
"""
from __future__ import annotations

from rclpy.node import Node

from roleswitch_msgs.msg import WorldStatus
from roleswitch_robot.ros.spin import param_descriptor, positive_param, run_node, typed_param


class SimInfo(Node):
    def __init__(self) -> None:
        super().__init__("sim_info")
        self.declare_parameter("map", "lab", param_descriptor("map name reported in world_status"))
        self.declare_parameter("rate_hz", 2.0, param_descriptor("heartbeat rate [Hz]"))
        self.map_name = typed_param(self, "map", str)
        rate = positive_param(self, "rate_hz")
        self.iteration = 0
        self.pub = self.create_publisher(WorldStatus, "world_status", 10)
        self.create_timer(1.0 / rate, self._tick)
        self.get_logger().info(f"namespace={self.get_namespace()} map={self.map_name} rate_hz={rate}")

    def _tick(self) -> None:
        msg = WorldStatus()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.map_name = self.map_name
        msg.iteration = self.iteration
        self.pub.publish(msg)
        self.iteration += 1


def main(args: list[str] | None = None) -> None:
    run_node(SimInfo, args)


if __name__ == "__main__":
    main()
