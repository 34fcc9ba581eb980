"""robot_stack: one robot's four nodes (blob_detector, trigger_node, role_selector,
behaviour) in one process and one executor — the same nodes, names and topics as four
`ros2 run`s, for machines where a process per node costs too much (6 simulated robots
on 2 cores: `scripts/sim.sh --composed`).

The nodes read their parameters once, at start-up (none changes at run time), so here they
start without rclpy's six parameter services each: the executor re-scans every service at
every wake-up, and these 24 were the largest part of its entities. For `ros2 param get`,
run the nodes as separate processes.

`robot_stack --no-detector --ros-args ...` leaves blob_detector out: with world_sim's
geometric perception the world publishes the blobs itself.
"""
from __future__ import annotations

import sys
from functools import partial

from rclpy.utilities import remove_ros_args

from ..ros.spin import run_nodes
from .behaviour import Behaviour
from .blob_detector import BlobDetector
from .role_selector import RoleSelector
from .trigger_node import TriggerNode


def main(args: list[str] | None = None) -> None:
    argv = sys.argv if args is None else args
    own = remove_ros_args(argv)[1:]
    unknown = [a for a in own if a != "--no-detector"]
    if unknown:
        raise SystemExit(f"robot_stack: unknown option {unknown[0]!r} (only --no-detector, before --ros-args)")
    nodes = (TriggerNode, RoleSelector, Behaviour) if "--no-detector" in own else \
        (BlobDetector, TriggerNode, RoleSelector, Behaviour)
    run_nodes([partial(node, start_parameter_services=False) for node in nodes], argv)


if __name__ == "__main__":
    main()
