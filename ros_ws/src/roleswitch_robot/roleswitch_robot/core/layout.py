"""One robot's state as a float64 row: R_<NAME> index constants.

Pose and memory are in the robot's odom frame (in simulation odom = world). The world
writes R_STATUS, R_HOLDING and the R_EV_* event flags; the robot core writes the rest.
"""
from __future__ import annotations

import numpy as np

from .slots import Slots

_row = Slots()      # the robot row: each slot's number is its place below

R_X, R_Y, R_TH = _row(3)                 # [m, m, rad] pose
R_V, R_W = _row(2)                       # [m/s, rad/s] command issued this iteration
R_STATUS = _row()                        # 0 alive, 1 killed, 2 stuck (world's truth)
R_ROLE = _row()                          # FORAGER/SOLDIER/MECHANIC
R_FSA = _row()                           # role FSA state (fsa.py)
R_HOLDING = _row()                       # 1 while a mine is on the electromagnet (world's truth)
R_MAGNET = _row()                        # electromagnet command
R_MARKER_CMD = _row()                    # MARKER_NONE / MARKER_PLACE / MARKER_REMOVE (this iteration)
R_MARKER_X, R_MARKER_Y = _row(2)         # [m] where to place
R_MARKER_ID = _row()                     # marker to remove (-1 = nearest)
R_BASE_KNOWN, R_BASE_X, R_BASE_Y = _row(3)  # last known base location
R_WANDER_DIR, R_WANDER_T = _row(2)       # [rad odom] wander heading, iterations left
R_ENEMY_T, R_ENEMY_X, R_ENEMY_Y = _row(3)  # last enemy fix: iteration, position
R_ENEMY_VX, R_ENEMY_VY = _row(2)         # [m/iteration] estimated enemy velocity
R_CONTROLLER = _row()                    # teams.py: FIXED, HANDCODED, QLEARN
R_QL_PREV_S, R_QL_PREV_A = _row(2)       # last decision (-1 = none: restart)
R_QL_TIMER = _row()                      # iterations since the last decision
R_QL_REWARD = _row()                     # reward accumulated since the last decision
R_QL_BITS = _row()                       # trigger bits at the last consultation
R_QL_LEARNING_RATE, R_QL_EXPLORATION_RATE = _row(2)           # this trial's learning / exploration rate
R_QL_DECISIONS, R_QL_EXPLORED = _row(2)  # counters
R_QL_REASON = _row()                     # why the last decision: 0 start, 1 event, 2 triggers, 3 timeout
R_EV_DELIVERED = _row()                  # world: this robot dropped a mine at the base this iteration
R_EV_FIXED = _row()                      # world: this robot repaired a dead robot this iteration
R_EV_REPAIRED = _row()                   # world: this robot was repaired this iteration
R_ITER = _row()                          # iteration counter seen by the robot
R_ROLE_T0, R_ROLE_T1, R_ROLE_T2 = _row(3)  # iterations spent alive in each role
R_DELIVERED, R_FIXES = _row(2)           # totals
R_GOAL_X, R_GOAL_Y = _row(2)             # current MOVE_TO goal (for logs and pictures)
R_COS_TH, R_SIN_TH = _row(2)             # cos, sin of R_TH, set by robot.begin_step: the schemas rotate
                                         # by the heading several times an iteration
R_COS_FOR = _row()                       # the R_TH that R_COS_TH / R_SIN_TH belong to (the world's
                                         # sensing has often computed them already)
R_WANDER_COS, R_WANDER_SIN = _row(2)     # cos, sin of R_WANDER_DIR, set when it is drawn
# iterations spent alive in each FSA state, in fsa.FSA_NAMES order (R_FSA_T0 + state)
R_FSA_T0, R_FSA_T1, R_FSA_T2, R_FSA_T3, R_FSA_T4, R_FSA_T5, R_FSA_T6, R_FSA_T7, R_FSA_T8, R_FSA_T9 = _row(10)
R_MK_BEST, R_MK_WAIT = _row(2)           # MOVE_TO_MARKER: nearest range to the marker so far, iterations
                                         # without coming closer (a crowded marker: fsa.forager_step)
N_ROBOT = _row.count

# R_MARKER_CMD values: the marker command of this iteration
MARKER_NONE, MARKER_PLACE, MARKER_REMOVE = 0.0, 1.0, 2.0

VISITED_CELLS = 32   # the AVOID_PAST map of a robot: 32 x 32 cells of past_cell (2 m), wrapping (schemas.py)

REASONS = ("start", "event", "triggers", "timeout")


def new_robot_row(x: float, y: float, theta: float, role: int, controller: int) -> np.ndarray:
    r = np.zeros(N_ROBOT)
    r[R_X], r[R_Y], r[R_TH] = x, y, theta
    r[R_COS_TH], r[R_SIN_TH] = np.cos(theta), np.sin(theta)
    r[R_COS_FOR] = theta
    r[R_WANDER_COS] = 1.0
    r[R_ROLE] = role
    r[R_CONTROLLER] = controller
    r[R_QL_PREV_S] = r[R_QL_PREV_A] = -1.0
    r[R_QL_BITS] = -1.0
    r[R_MARKER_ID] = -1.0
    r[R_ENEMY_T] = -1e9
    return r
