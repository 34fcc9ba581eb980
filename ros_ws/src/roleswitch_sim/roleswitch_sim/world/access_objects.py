"""Named access to a Worlds' objects, learners and senses: the mines, the markers and the
dead-robot pole; the Q-tables, frozen learning and the streams carried across trials; the
sonar and the blobs a robot sees (mixed into Worlds through access.WorldsAccess)."""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from roleswitch_robot.core.params import P_EXPLORATION_RATE, P_LEARNING

from .geometry import new_near_tables
from .sensing import B_ID, B_KIND, B_RANGE, B_X, B_Y, BLOB_ROWS, SONAR_ANGLES, sense_blobs, sonar_ranges
from .world_layout import (
    K_ACTIVE,
    K_X,
    K_Y,
    M_STATE,
    M_X,
    M_Y,
    MINE_DELIVERED,
    MINE_GROUND,
    N_SONAR,
    W_DEAD_POLE,
    W_DELIVERED,
    W_POLE_X,
    W_POLE_Y,
)


class ObjectsAccess:
    """The mines, the markers and the dead-robot pole."""

    def mines_left(self, b: int = 0) -> int:
        return self.n_mines - int(self.W[b, W_DELIVERED])

    def mines_not_delivered(self, b: int = 0) -> list[tuple[int, float, float]]:
        """(index, x, y) of world b's mines on the ground or carried."""
        m = self.M[b]
        return [(k, float(m[k, M_X]), float(m[k, M_Y])) for k in range(self.n_mines) if m[k, M_STATE] != MINE_DELIVERED]

    def ground_mines(self, b: int = 0) -> list[tuple[float, float]]:
        """(x, y) of world b's mines lying on the ground (not carried, not delivered)."""
        m = self.M[b]
        return [(float(m[k, M_X]), float(m[k, M_Y])) for k in np.flatnonzero(m[:, M_STATE] == MINE_GROUND)]

    def mines(self, b: int = 0) -> np.ndarray:
        """(mines, 4) x, y, state, carrier of world b's mines (layout M_*)."""
        return self.M[b].copy()

    def active_markers(self, b: int = 0) -> list[tuple[int, float, float]]:
        """(slot, x, y) of world b's markers that stand."""
        K = self.K[b]
        return [(int(k), float(K[k, K_X]), float(K[k, K_Y])) for k in np.flatnonzero(K[:, K_ACTIVE] > 0.0)]

    def dead_pole(self, b: int = 0) -> tuple[bool, float, float]:
        """Whether the operator's dead-robot pole stands, and where."""
        w = self.W[b]
        return bool(w[W_DEAD_POLE] > 0.0), float(w[W_POLE_X]), float(w[W_POLE_Y])

    def set_dead_pole(self, b: int, present: bool, x: float, y: float) -> None:
        self.W[b, W_DEAD_POLE] = 1.0 if present else 0.0
        self.W[b, W_POLE_X], self.W[b, W_POLE_Y] = x, y


class LearningAccess:
    """Learning: the Q-tables, frozen learning, the random streams carried across trials."""

    def set_q_table(self, b: int, i: int, q: np.ndarray) -> None:
        """Robot i of world b plays from table q (48 x 3; a loaded policy)."""
        q = np.asarray(q, dtype=np.float64)
        if q.shape != self.Q.shape[2:]:
            raise ValueError(f"a Q-table has shape {self.Q.shape[2:]}, got {q.shape}")
        self.Q[b, i] = q

    def q_tables(self) -> np.ndarray:
        """(B, N, 48, 3) a copy of every robot's Q-table (training keeps them; policies)."""
        return self.Q.copy()

    def set_q_tables(self, q: np.ndarray) -> None:
        """Every robot of every world plays from q (B, N, 48, 3), e.g. the tables a training left."""
        q = np.asarray(q, dtype=np.float64)
        if q.shape != self.Q.shape:
            raise ValueError(f"Q-tables have shape {self.Q.shape}, got {q.shape}")
        self.Q[:] = q

    def freeze_learning(self) -> None:
        """Every learner plays greedy from its table and no longer updates it (transfer to a
        robot: learning 0, exploration rate 0)."""
        self.params[:, :, P_LEARNING] = 0.0
        self.params[:, :, P_EXPLORATION_RATE] = 0.0

    def carried_streams(self, b: int = 0) -> list[int]:
        """The random streams that go on from trial to trial in world b (robots', learners');
        the world's and the hazards' start afresh in every episode."""
        n = self.N
        return [int(v) for v in self.S[b, 1:n + 1]] + [int(v) for v in self.S[b, 2 * n + 1:3 * n + 1]]

    def set_carried_streams(self, b: int, streams: Sequence[int]) -> None:
        """Put back what carried_streams gave (a resumed training)."""
        n = self.N
        if len(streams) != 2 * n:
            raise ValueError(f"carried streams: {2 * n} for {n} robots, got {len(streams)}")
        s = np.array(streams, dtype=np.uint64)
        self.S[b, 1:n + 1], self.S[b, 2 * n + 1:3 * n + 1] = s[:n], s[n:]


class SensingAccess:
    """What the robots sense: sonar ranges, the blobs a robot sees, the obstacle tables."""

    sonar_angles = SONAR_ANGLES      # [rad] of the 16 sonars, as sonar() orders them

    def sonar(self, b: int = 0) -> np.ndarray:
        """(N, 16) sonar ranges [m from the rim] of world b's robots (sensing.SONAR_ANGLES)."""
        out = np.empty((self.N, N_SONAR))
        for i in range(self.N):
            sonar_ranges(i, self.R[b], self.obstacles, self.wp, out[i])
        return out

    def blobs_seen(self, b: int, i: int, wp: np.ndarray | None = None) -> np.ndarray:
        """(n, 5) robot i's geometric blob list in world b, in the engine's order: kind,
        forward, left [m, robot frame], range [m], object id — what the engine's robot
        perceives (world_sim's geometric perception publishes it as the robot's blobs);
        `wp`: another world parameter row to sense with (e.g. without the camera sensor)."""
        buf = np.empty((BLOB_ROWS, self.N + self.K.shape[1] + self.n_mines + 4))
        n = sense_blobs(i, self.R[b], self.M[b], self.K[b], self.W[b], self.obstacles,
                        self.wp if wp is None else wp, buf)
        return buf[[B_KIND, B_X, B_Y, B_RANGE, B_ID], :n].T.copy()

    def near_tables(self) -> tuple[np.ndarray, np.ndarray]:
        """Fresh near-obstacle tables for one world's robots (geometry.new_near_tables)."""
        return new_near_tables(self.N, self.obstacles)



