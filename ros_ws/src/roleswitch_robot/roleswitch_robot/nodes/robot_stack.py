"""robot_stack: one robot's four nodes (blob_detector, trigger_node, role_selector,
behaviour) in one process and one executor — the same nodes, names and topics as four
`ros2 run`s, for machines where a process per node costs too much (6 simulated robots
on 2 cores: `scripts/sim.sh --composed`).

The nodes read their parameters once, at start-up (none changes at run time), so here they
start without rclpy's six parameter services each: the executor re-scans every service at
every wake-up, and these 24 were the largest part of its entities. For `ros2 param get`,
run the nodes as separate processes.
"""
from __future__ import annotations

from functools import partial

from .behaviour import Behaviour
from .blob_detector import BlobDetector
from .role_selector import RoleSelector
from .spin import run_nodes
from .trigger_node import TriggerNode


def main(args: list[str] | None = None) -> None:
    run_nodes([partial(node, start_parameter_services=False)
               for node in (BlobDetector, TriggerNode, RoleSelector, Behaviour)], args)


if __name__ == "__main__":
    main()
