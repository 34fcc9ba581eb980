"""A robot's status (PAPER §2): alive, or dead and why. The world's truth in R_STATUS;
the same numbers as roleswitch_msgs/RobotStatus (a test checks it)."""
from __future__ import annotations

ALIVE = 0.0
KILLED = 1.0     # the enemy came within its kill radius
STUCK = 2.0      # a terrain hazard (a mud pit)
STATUS_NAMES = ("ALIVE", "KILLED", "STUCK")
COLOURS = ("blue", "yellow", "yellow")   # what the robot shows: yellow while dead (PAPER §2)


def is_alive(status: float) -> bool:
    return bool(status == ALIVE)
