"""msg_echo: republish every roleswitch_msgs type, `in/<type>` -> `out/<type>`.

A link check between two machines or namespaces (e.g. a laptop and a robot): publish on
`<ns>/in/blobs` and watch `<ns>/out/blobs`. Logs its namespace and parameters at start.
"""
from __future__ import annotations

import re

from rclpy.node import Node

import roleswitch_msgs.msg as rsm
from roleswitch_robot.ros.spin import param_descriptor, run_node, typed_param

MESSAGE_TYPES = (rsm.Blob, rsm.Blobs, rsm.Triggers, rsm.Role, rsm.BehaviourEvent,
                 rsm.BehaviourState, rsm.RobotStatus, rsm.WorldStatus, rsm.MarkerRequest)


def topic_of(msg_type: type) -> str:
    """CamelCase type name -> snake_case topic suffix (BehaviourEvent -> behaviour_event)."""
    return re.sub(r"(?<!^)(?=[A-Z])", "_", msg_type.__name__).lower()


class MsgEcho(Node):
    def __init__(self) -> None:
        super().__init__("msg_echo")
        self.declare_parameter("qos_depth", 10, param_descriptor("history depth of every topic"))
        depth = typed_param(self, "qos_depth", int, lambda n: n > 0, "an integer > 0")
        self.echoed = 0
        self._pubs = {}
        for t in MESSAGE_TYPES:
            name = topic_of(t)
            pub = self.create_publisher(t, f"out/{name}", depth)
            self._pubs[t] = pub
            self.create_subscription(t, f"in/{name}", self._make_cb(pub), depth)
        self.get_logger().info(
            f"namespace={self.get_namespace()} qos_depth={depth} echoing {len(MESSAGE_TYPES)} types")

    def _make_cb(self, pub):
        def cb(msg) -> None:
            self.echoed += 1
            pub.publish(msg)
        return cb

    def on_shutdown(self) -> None:
        self.get_logger().info(f"echoed {self.echoed} messages")


def main(args: list[str] | None = None) -> None:
    run_node(MsgEcho, args)


if __name__ == "__main__":
    main()
