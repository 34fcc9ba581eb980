"""Array layout of B worlds: index constants of the per-world scalar row (W_*) and of the
world parameter row (WP_*). Robots use roleswitch_robot.core.layout (R_*)."""
from __future__ import annotations

# Per-world scalars W[b, :]
W_ITER = 0            # iterations done
W_DONE = 1            # 1 when finished
W_RESULT = 2          # the metric: iterations to clear, or 1e6 when every robot died / the cap hit
W_CLEARED = 3         # 1 when every mine was delivered
W_DELIVERED = 4
W_DEATHS = 5          # kills + hazards
W_KILLS = 6
W_STUCK = 7
W_REPAIRS = 8
W_INTERCEPTS = 9
W_MARKERS_PLACED = 10
W_MARKERS_REMOVED = 11
W_PICKED = 12
W_EN_X, W_EN_Y = 13, 14
W_EN_MODE = 15        # ENEMY_WAIT (hidden at the edge), ENEMY_HUNT, ENEMY_RETREAT
W_EN_TIMER = 16       # iterations left to wait
W_EN_TX, W_EN_TY = 17, 18   # retreat point
W_EN_TARGET = 19      # robot being hunted (-1 none)
W_DEAD_POLE = 20      # 1 while the operator's dead-robot pole stands (lab)
W_TRIAL = 21
W_POLE_X, W_POLE_Y = 22, 23   # where the dead-robot pole stands
W_EN_HEADING = 24     # [rad] the teleop enemy's heading (a human drives it: Worlds.move_teleop_enemy)
W_LAST_DELIVERY = 25  # the iteration of the last delivery (0 = none yet)
W_END = 26            # why the run ended: END_* (0 = running)
N_W = 27
N_W_HASHED = 24       # state_hashes covers W[:, :N_W_HASHED], the slots that existed when it was written

END_RUNNING, END_CLEARED, END_ALL_DEAD, END_CAP, END_STOPPED = 0, 1, 2, 3, 4
END_NAMES = ("running", "cleared", "all_dead", "cap", "stopped")   # stopped: ended from outside (Worlds.end_run)

ENEMY_WAIT, ENEMY_HUNT, ENEMY_RETREAT = 0, 1, 2
ENEMY_MODE_NAMES = ("WAIT", "HUNT", "RETREAT")

# Mines M[b, m, :] and markers K[b, k, :]
M_X, M_Y, M_STATE, M_CARRIER = 0, 1, 2, 3
MINE_GROUND, MINE_CARRIED, MINE_DELIVERED = 0, 1, 2
K_X, K_Y, K_ACTIVE = 0, 1, 2
MAX_MARKERS = 64

# Object ids in blob lists: robots 1..N, base 100, enemy 200, dead pole 300, mines 1000+m, markers 5000+k
ID_BASE, ID_ENEMY, ID_DEAD_POLE, ID_MINE0, ID_MARKER0 = 100, 200, 300, 1000, 5000

# World parameters WP[:]
WP_WIDTH, WP_HEIGHT = 0, 1
WP_BASE_X, WP_BASE_Y, WP_BASE_R = 2, 3, 4
WP_ROBOT_RADIUS = 5        # [m] Pioneer2-DXE footprint ~0.44 x 0.38 m -> 0.25 m circle
WP_DT = 6                  # [s] per iteration
WP_MAX_V = 7               # [m/s] the world clamps commands to the hardware limit
WP_MAX_W = 8               # [rad/s]
WP_EN_SPEED = 9            # [m/s]
WP_EN_WAIT = 10            # [iterations]
WP_INTERCEPT = 11          # [m]
WP_KILL = 12               # [m]
WP_HAZARD_MAX = 13         # [iterations]
WP_SENSE = 14              # [m] pole sensing range
WP_MINE_SENSE = 15         # [m]
WP_GRAB = 16               # [m] electromagnet reach, centre to mine
WP_MARKER_MERGE = 17       # [m] no new marker within this distance of an active one
WP_MARKER_REACH = 18       # [m] a robot can remove a marker this close
WP_FIX_RADIUS = 19         # [m] contact distance for a repair (centre to centre)
WP_MAX_ITER = 20           # hard cap (1e6)
WP_DEAD_SCORE = 21         # the score when every robot is dead (1e6)
WP_FOV = 22                # [rad] field of view of the blob sensor (2*pi: all round, as MissionLab)
WP_SONAR_RANGE = 23        # [m] max range of an obstacle echo
WP_EN_FIRST_WAIT = 24
WP_SONAR_PERCEPT = 25      # 1: robots avoid obstacles from the 16 sonar ranges (as on the real robot);
                           # 0: from the nearest point of every object (MissionLab's obstacle list, faster)
WP_EN_TELEOP = 26          # 1: a human drives the enemy (world_sim, /enemy/cmd_vel); 0: scripted
WP_FROZEN_COMMANDS = 27    # 1: robots keep their last commands (no robot_step): the world's own cost (bench)
WP_EN_SENSE = 28           # [m] range at which the enemy's pole is seen (<= WP_SENSE; the enemy study varies it)
N_WP = 29

# Events of the last iteration E[b, i, EV_*]: how many times each happened to/by robot i
# (the vocabulary is the core's: roleswitch_robot.core.events).
from roleswitch_robot.core.events import (  # noqa: E402,F401  (re-exported for the world's modules)
    EV_DELIVERED,
    EV_DROPPED,
    EV_FIXED,
    EV_INTERCEPTED,
    EV_KILLED,
    EV_MARKER_PLACED,
    EV_MARKER_REMOVED,
    EV_PICKED,
    EV_REPAIRED,
    EV_STUCK,
    EVENT_NAMES,
    N_EV,
)

# The 16 sonar directions of a Pioneer2-DXE [deg, CCW from the heading]: front ring, then rear ring.
SONAR_ANGLES_DEG = (90.0, 50.0, 30.0, 10.0, -10.0, -30.0, -50.0, -90.0,
                    -90.0, -130.0, -150.0, -170.0, 170.0, 150.0, 130.0, 90.0)
N_SONAR = 16
