"""Draw a world top-down to PNG: arena, obstacles, patches, mines, markers, base, robots
coloured by role (dead robots yellow, as in the paper), the enemy, and trails."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from roleswitch_robot.core.layout import R_ROLE, R_STATUS, R_TH, R_X, R_Y
from roleswitch_robot.core.roles import ROLES
from roleswitch_robot.files import atomic_path

from .state import ROBOT_RADIUS, Worlds
from .world_layout import (
    ENEMY_MODE_NAMES,
    ENEMY_WAIT,
    K_ACTIVE,
    K_X,
    K_Y,
    M_CARRIER,
    M_STATE,
    M_X,
    M_Y,
    MINE_CARRIED,
    MINE_GROUND,
    W_DEAD_POLE,
    W_DELIVERED,
    W_EN_MODE,
    W_EN_X,
    W_EN_Y,
    W_ITER,
    W_POLE_X,
    W_POLE_Y,
)

ROLE_COLOURS = {0: "tab:green", 1: "tab:red", 2: "tab:purple"}
DEAD_COLOUR = "gold"


class TrailRecorder:
    """Positions of every robot of world b, sampled each `every` iterations."""

    def __init__(self, worlds: Worlds, b: int = 0) -> None:
        self.worlds, self.b = worlds, b
        self.points: list[np.ndarray] = []

    def sample(self) -> None:
        self.points.append(self.worlds.R[self.b, :, [R_X, R_Y]].T.copy())

    def trails(self) -> np.ndarray:
        return np.stack(self.points, axis=1) if self.points else np.zeros((self.worlds.N, 0, 2))


def draw_world(worlds: Worlds, path: str | Path, b: int = 0, trails: np.ndarray | None = None,
               title: str | None = None) -> Path:
    """Write world b as a PNG (atomically) and return the path."""
    import matplotlib.pyplot as plt
    fig = world_figure(worlds, b, trails, title)
    try:
        with atomic_path(path, suffix=".png") as tmp:
            fig.savefig(tmp)
    finally:
        plt.close(fig)
    return Path(path)


def world_rgb(worlds: Worlds, b: int = 0, title: str | None = None) -> np.ndarray:
    """World b's top-down picture as an (H, W, 3) uint8 array (PettingZoo's rgb_array)."""
    import matplotlib.pyplot as plt
    fig = world_figure(worlds, b, None, title)
    try:
        fig.canvas.draw()
        return np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy()
    finally:
        plt.close(fig)


def world_figure(worlds: Worlds, b: int = 0, trails: np.ndarray | None = None, title: str | None = None):
    """World b drawn top-down on a new matplotlib figure (the caller closes it)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Rectangle

    spec, R, M, K, W = worlds.spec, worlds.R[b], worlds.M[b], worlds.K[b], worlds.W[b]
    scale = 10.0 / max(spec.width, spec.height)
    fig, ax = plt.subplots(figsize=(spec.width * scale + 2.5, spec.height * scale + 0.8), dpi=110)
    ax.add_patch(Rectangle((0, 0), spec.width, spec.height, fill=False, lw=2, ec="black"))
    for o in spec.obstacles:
        ax.add_patch(Circle((o.x, o.y), o.radius, color="dimgray"))
    for p in spec.patches:
        ax.add_patch(Circle((p.x, p.y), p.radius, fill=False, ls="--", ec="saddlebrown", lw=0.8))
    ax.add_patch(Circle((spec.base_x, spec.base_y), spec.base_radius, color="tab:blue", alpha=0.25))
    ax.plot(spec.base_x, spec.base_y, "s", color="tab:blue", ms=9, label="base")
    ground = M[:, M_STATE] == MINE_GROUND
    ax.plot(M[ground, M_X], M[ground, M_Y], ".", color="black", ms=4, label="mine")
    active = K[:, K_ACTIVE] > 0
    if active.any():
        ax.plot(K[active, K_X], K[active, K_Y], "^", color="darkorange", ms=7, label="marker")
    if trails is not None and trails.shape[1] > 1:
        for i in range(worlds.N):
            ax.plot(trails[i, :, 0], trails[i, :, 1], "-", lw=0.5, alpha=0.5, color=ROLE_COLOURS[int(R[i, R_ROLE]) % 3])
    for i in range(worlds.N):
        dead = R[i, R_STATUS] != 0
        colour = DEAD_COLOUR if dead else ROLE_COLOURS[int(R[i, R_ROLE]) % 3]
        ax.add_patch(Circle((R[i, R_X], R[i, R_Y]), max(ROBOT_RADIUS, 0.012 * max(spec.width, spec.height)), color=colour,
                            ec="black" if dead else "tab:blue", lw=1.2))
        ax.plot([R[i, R_X], R[i, R_X] + 0.8 * np.cos(R[i, R_TH])], [R[i, R_Y], R[i, R_Y] + 0.8 * np.sin(R[i, R_TH])],
                "-", color="black", lw=0.8)
        ax.annotate(str(i + 1), (R[i, R_X], R[i, R_Y]), fontsize=7, ha="center", va="center")
    carried = M[:, M_STATE] == MINE_CARRIED
    for m in np.flatnonzero(carried):
        i = int(M[m, M_CARRIER])
        ax.plot(R[i, R_X], R[i, R_Y], "o", mfc="none", mec="black", ms=10)
    if W[W_DEAD_POLE] > 0:
        ax.plot(W[W_POLE_X], W[W_POLE_Y], "P", color=DEAD_COLOUR, mec="black", ms=10, label="dead-robot pole")
    ax.plot(W[W_EN_X], W[W_EN_Y], "X", color="red", mec="black", ms=11,
            alpha=0.4 if W[W_EN_MODE] == ENEMY_WAIT else 1.0, label=f"enemy ({ENEMY_MODE_NAMES[int(W[W_EN_MODE])]})")
    for r, c in ROLE_COLOURS.items():
        ax.plot([], [], "o", color=c, label=ROLES[r])
    ax.plot([], [], "o", color=DEAD_COLOUR, label="dead/stuck")
    ax.set_xlim(-0.5, spec.width + 0.5)
    ax.set_ylim(-0.5, spec.height + 0.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title or f"{spec.name}: iteration {int(W[W_ITER])}, "
                 f"{int(W[W_DELIVERED])}/{worlds.n_mines} mines delivered")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.tight_layout()
    return fig
