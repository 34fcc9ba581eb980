"""trigger_node: blobs -> triggers (the four perceptual triggers of the paper, §3).

Parameters: detect_range [m] (30), safety_margin [m] (3). The computation is the core's
(percept + triggers), the same the fast engine runs.
"""
from __future__ import annotations

from rclpy.node import Node

from roleswitch_msgs.msg import Blobs, Triggers

from ..core.percept import fold_blobs, new_percept
from ..core.row import ParamRow, PerceptRow
from ..core.triggers import detect_dead, detect_enemy, is_dieoff, is_invasion, threshold
from ..ros.convert import blob_rows
from ..ros.robot_parameters import declare_robot_params, robot_params
from ..ros.spin import run_node
from ..warm import warm_kernels


class TriggerNode(Node):
    def __init__(self, **node_options) -> None:
        super().__init__("trigger_node", **node_options)
        warm_kernels()       # loaded now, not at the first blob / echo of a timed run
        fields = declare_robot_params(self, ("detect_range", "safety_margin"))
        self.params = robot_params(self, fields)
        self.pub = self.create_publisher(Triggers, "triggers", 10)
        self.create_subscription(Blobs, "blobs", self._blobs, 10)

    def _blobs(self, msg: Blobs) -> None:
        p = new_percept()
        fold_blobs(p, blob_rows(msg), self.params)
        t = Triggers()
        t.header = msg.header
        t.detect_enemy, t.is_invasion = bool(detect_enemy(p)), bool(is_invasion(p, self.params))
        t.detect_dead, t.is_dieoff = bool(detect_dead(p)), bool(is_dieoff(p, self.params))
        t.enemy_sum, t.dead_sum = PerceptRow(p).en_sum, PerceptRow(p).dd_sum
        t.threshold, t.detect_range = float(threshold(self.params)), float(ParamRow(self.params).detect_range)
        self.pub.publish(t)


def main(args: list[str] | None = None) -> None:
    run_node(TriggerNode, args)


if __name__ == "__main__":
    main()
