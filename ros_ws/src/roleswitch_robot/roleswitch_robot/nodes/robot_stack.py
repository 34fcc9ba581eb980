"""robot_stack: one robot's four nodes (blob_detector, trigger_node, role_selector,
behaviour) in one process and one executor — the same nodes, names and topics as four
`ros2 run`s, for machines where a process per node costs too much (6 simulated robots
on 2 cores: `scripts/sim.sh --composed`).
"""
from __future__ import annotations

from .behaviour import Behaviour
from .blob_detector import BlobDetector
from .role_selector import RoleSelector
from .spin import run_nodes
from .trigger_node import TriggerNode


def main(args: list[str] | None = None) -> None:
    run_nodes([BlobDetector, TriggerNode, RoleSelector, Behaviour], args)


if __name__ == "__main__":
    main()
