"""Array layout of B worlds: index constants of the per-world scalar row (W_*) and of the
world parameter row (WP_*). Robots use roleswitch_robot.core.layout (R_*)."""
from __future__ import annotations

from roleswitch_robot.core.slots import Slots

_world, _wp = Slots(), Slots()     # the per-world row and the world parameter row, slot after slot

# Per-world scalars W[b, :]
W_ITER = _world()     # iterations done
W_DONE = _world()     # 1 when finished
W_RESULT = _world()   # the metric: iterations to clear, or 1e6 when every robot died / the cap hit
W_CLEARED = _world()  # 1 when every mine was delivered
W_DELIVERED = _world()
W_DEATHS = _world()   # kills + hazards
W_KILLS = _world()
W_STUCK = _world()
W_REPAIRS = _world()
W_INTERCEPTS = _world()
W_MARKERS_PLACED = _world()
W_MARKERS_REMOVED = _world()
W_PICKED = _world()
W_EN_X, W_EN_Y = _world(2)
W_EN_MODE = _world()  # ENEMY_WAIT (hidden at the edge), ENEMY_HUNT, ENEMY_RETREAT
W_EN_TIMER = _world()  # iterations left to wait
W_EN_TX, W_EN_TY = _world(2)  # retreat point
W_EN_TARGET = _world()  # robot being hunted (-1 none)
W_DEAD_POLE = _world()  # 1 while the operator's dead-robot pole stands (lab)
W_TRIAL = _world()
W_POLE_X, W_POLE_Y = _world(2)  # where the dead-robot pole stands
W_EN_HEADING = _world()  # [rad] the teleop enemy's heading (a human drives it: Worlds.move_teleop_enemy)
W_LAST_DELIVERY = _world()  # the iteration of the last delivery (0 = none yet)
W_END = _world()      # why the run ended: END_* (0 = running)
N_W = _world.count
N_W_HASHED = W_EN_HEADING   # Worlds.digest covers W[:, :N_W_HASHED], the slots that existed when it was written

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
WP_WIDTH, WP_HEIGHT = _wp(2)
WP_BASE_X, WP_BASE_Y, WP_BASE_R = _wp(3)
WP_ROBOT_RADIUS = _wp()    # [m] Pioneer2-DXE footprint ~0.44 x 0.38 m -> 0.25 m circle
WP_DT = _wp()              # [s] per iteration
WP_MAX_V = _wp()           # [m/s] the world clamps commands to the hardware limit
WP_MAX_W = _wp()           # [rad/s]
WP_ENEMY_SPEED = _wp()        # [m/s]
WP_ENEMY_WAIT = _wp()         # [iterations]
WP_INTERCEPT_RADIUS = _wp()       # [m]
WP_KILL_RADIUS = _wp()            # [m]
WP_HAZARD_MAX_INTERVAL = _wp()      # [iterations]
WP_SENSE = _wp()           # [m] pole sensing range
WP_MINE_SENSE = _wp()      # [m]
WP_GRAB = _wp()            # [m] electromagnet reach, centre to mine
WP_MARKER_MERGE = _wp()    # [m] no new marker within this distance of an active one
WP_MARKER_REACH = _wp()    # [m] a robot can remove a marker this close
WP_FIX_RADIUS = _wp()      # [m] contact distance for a repair (centre to centre)
WP_MAX_ITER = _wp()        # hard cap (1e6)
WP_DEAD_SCORE = _wp()      # the score when every robot is dead (1e6)
WP_FOV = _wp()             # [rad] field of view of the blob sensor (2*pi: all round, as MissionLab)
WP_SONAR_RANGE = _wp()     # [m] max range of an obstacle echo
WP_ENEMY_FIRST_WAIT = _wp()
WP_SONAR_PERCEPT = _wp()   # 1: robots avoid obstacles from the 16 sonar ranges (as on the real robot);
                           # 0: from the nearest point of every object (MissionLab's obstacle list, faster)
WP_ENEMY_TELEOP = _wp()       # 1: a human drives the enemy (world_sim, /enemy/cmd_vel); 0: scripted
WP_FROZEN_COMMANDS = _wp()  # 1: robots keep their last commands (no robot_step): the world's own cost (bench)
WP_ENEMY_SEEN_RANGE = _wp()        # [m] range at which the enemy's pole is seen (<= WP_SENSE; the enemy study varies it)
WP_DEAD_KEEPS_LOAD = _wp() # 1: a robot that dies carrying keeps its mine on the magnet; 0: drops it where it stands
# the camera sensor (world/camera_sensor.py): 1 = blobs as the camera path reads them
WP_CAMERA = _wp()
WP_CAM_WIDTH, WP_CAM_FOCAL, WP_CAM_CX, WP_CAM_CY, WP_CAM_MOUNT = _wp(5)    # [px] x4, [m]
WP_POLE_RADIUS, WP_POLE_BOTTOM, WP_POLE_TOP = _wp(3)                       # [m]
WP_CAM_MIN_PX, WP_CAM_RANGE_SIGMA, WP_CAM_MARGIN = _wp(3)                  # [px], relative, [px]
# per object kind, in KIND_* order from ENEMY to ROBOT_DEAD: its bands' colours (camera_sensor.pack_bands)
WP_BANDS_ENEMY, WP_BANDS_BASE, WP_BANDS_MINE, WP_BANDS_MARKER, WP_BANDS_ROBOT_ALIVE, WP_BANDS_ROBOT_DEAD = _wp(6)
WP_CAM_JOIN = _wp()        # [px] two poles this many columns apart or nearer join in the camera's image
N_WP = _wp.count

# Rows of sensing's blob buffer (kind, x, y in the robot frame, range, id).
B_KIND, B_X, B_Y, B_RANGE, B_ID = 0, 1, 2, 3, 4
BLOB_ROWS = 5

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
