"""The event vocabulary: what happens to or by a robot in one iteration.

The world counts them per robot (E[b, i, EV_*]); robots get the reward events (PAPER §4:
a mine delivered, a robot fixed while MECHANIC). The codes are those of
roleswitch_msgs/BehaviourEvent (a test checks it), so a code goes into a message as it is;
EV_DROPPED is the world's own (a mine let go outside the base) and has no message.
"""
from __future__ import annotations

EV_PICKED = 0           # i picked a mine up with its electromagnet
EV_DELIVERED = 1        # i dropped a mine inside the base (reward)
EV_FIXED = 2            # i, a MECHANIC, repaired a robot or bumped the operator's dead-robot pole (reward)
EV_MARKER_PLACED = 3    # i placed a marker
EV_MARKER_REMOVED = 4   # i removed a marker
EV_INTERCEPTED = 5      # i, a SOLDIER, intercepted the enemy
EV_KILLED = 6           # the enemy killed i
EV_STUCK = 7            # a terrain hazard stopped i
EV_REPAIRED = 8         # i was repaired by a MECHANIC's contact
EV_DROPPED = 9          # i let go of a mine outside the base (or died holding it): the world's only
N_EV = 10
EVENT_NAMES = ("MINE_PICKED", "MINE_DELIVERED", "ROBOT_FIXED", "MARKER_PLACED", "MARKER_REMOVED",
               "ENEMY_INTERCEPTED", "KILLED", "STUCK", "REPAIRED", "MINE_DROPPED")
MESSAGE_EVENTS = tuple(range(EV_DROPPED))    # the codes a BehaviourEvent message carries
REWARD_EVENTS = (EV_DELIVERED, EV_FIXED)
