"""Geometric truth for the detector: which poles of a scene are fully visible in a camera
image (inside the frame, no nearer pole or obstacle overlapping their silhouette), and
random scenes with distractors for the accuracy benchmark."""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from roleswitch_robot.vision.camera import Camera
from roleswitch_robot.vision.palette import Palette

from ..render import NEAR, OBSTACLE_HEIGHT, Pole

GAP = 2  # [px] a fully visible pole keeps this margin to the frame and to every other pole


@dataclasses.dataclass(frozen=True)
class Truth:
    pole: Pole
    range: float          # [m] horizontal distance, robot to the pole's axis
    bearing: float        # [rad] CCW from the heading
    state: str            # "full", "partial" (cut or occluded) or "out" (behind / outside the frame)


def _box(cam: Camera, X: float, Y: float, r: float, z0: float, z1: float):
    mid = cam.project(X, Y, 0.5 * (z0 + z1))
    top, bot = cam.project(X, Y, z1), cam.project(X, Y, z0)
    if X - r <= NEAR or mid is None or top is None or bot is None:
        return None
    half = cam.fx * r / mid[2]
    return mid[0] - half, mid[0] + half, top[1], bot[1]


def pole_truth(cam: Camera, palette: Palette, x: float, y: float, theta: float, poles, obstacles=()) -> list[Truth]:
    ct, st = math.cos(theta), math.sin(theta)
    items = []
    for k, p in enumerate(poles):
        dx, dy = p.x - x, p.y - y
        X, Y = dx * ct + dy * st, -dx * st + dy * ct
        items.append((X, k, _box(cam, X, Y, palette.radius, palette.base_height,
                                 palette.base_height + palette.pole_height), math.hypot(dx, dy), math.atan2(Y, X)))
    for ox, oy, r in np.asarray(obstacles, dtype=float).reshape(-1, 3):
        dx, dy = ox - x, oy - y
        X, Y = dx * ct + dy * st, -dx * st + dy * ct
        items.append((X, -1, _box(cam, X, Y, r, 0.0, OBSTACLE_HEIGHT), 0.0, 0.0))
    out = []
    for X, k, box, rng, brg in items:
        if k < 0:
            continue
        if box is None or box[1] < 0 or box[0] > cam.width or box[3] < 0 or box[2] > cam.height:
            out.append(Truth(poles[k], rng, brg, "out"))
            continue
        m = GAP
        inside = box[0] >= m and box[1] <= cam.width - m and box[2] >= m and box[3] <= cam.height - m
        # hidden: a nearer silhouette overlaps it; touching: another pole's silhouette within GAP px
        # (their bands would merge into one blob, as on a real blob tracker)
        hidden = any(o[2] is not None and o[1] != k and (o[0] < X or o[1] >= 0) and o[2][0] < box[1] + (o[1] >= 0) * m
                     and o[2][1] > box[0] - (o[1] >= 0) * m and o[2][2] < box[3] + (o[1] >= 0) * m
                     and o[2][3] > box[2] - (o[1] >= 0) * m for o in items)
        out.append(Truth(poles[k], rng, brg, "full" if inside and not hidden else "partial"))
    return out


def random_scene(rng: np.random.Generator, palette: Palette, max_range: float = 12.0, n_poles: tuple = (1, 6),
                 n_obstacles: tuple = (0, 3)) -> tuple[list[Pole], np.ndarray]:
    """Poles of random kinds ahead of a robot at the origin facing +x, and a few obstacles."""
    kinds = list(palette.codes)
    poles = []
    for _ in range(int(rng.integers(n_poles[0], n_poles[1] + 1))):
        d = rng.uniform(0.8, max_range)
        b = rng.uniform(-0.8, 0.8)
        poles.append(Pole(kinds[int(rng.integers(len(kinds)))], d * math.cos(b), d * math.sin(b)))
    obs = []
    for _ in range(int(rng.integers(n_obstacles[0], n_obstacles[1] + 1))):
        d, b = rng.uniform(1.5, max_range), rng.uniform(-0.8, 0.8)
        obs.append((d * math.cos(b), d * math.sin(b), rng.uniform(0.2, 0.6)))
    return poles, np.array(obs, dtype=float).reshape(-1, 3)


def paint_distractors(img: np.ndarray, rng: np.random.Generator, palette: Palette, n: int = 6) -> np.ndarray:
    """Non-palette patches (red, white, brown, dark; they may overlap anything) and single
    palette-coloured bands or two-band stacks, kept apart from each other so that they
    cannot form a real 3-band pole: things a detector must never decode."""
    h, w = img.shape[:2]
    foreign = [(0, 0, 220), (245, 245, 245), (40, 70, 120), (20, 20, 20), (200, 150, 255)]
    cols = [c.bgr for c in palette.colours]
    placed: list[tuple[int, int, int, int]] = []     # palette patches, kept 3 px apart
    for _ in range(n):
        bw, bh = int(rng.integers(3, 30)), int(rng.integers(3, 30))
        x, y = int(rng.integers(1, w - bw - 1)), int(rng.integers(1, h - 2 * bh - 1))
        r = rng.random()
        if r < 0.4:
            img[y:y + bh, x:x + bw] = foreign[int(rng.integers(len(foreign)))]
            continue
        two = r >= 0.7
        box = (x - 3, y - 3, x + bw + 3, y + (2 if two else 1) * bh + 3)
        if any(box[0] < p[2] and box[2] > p[0] and box[1] < p[3] and box[3] > p[1] for p in placed):
            continue
        placed.append(box)
        if not two:
            img[y:y + bh, x:x + bw] = cols[int(rng.integers(len(cols)))]
        else:
            a, b = rng.choice(len(cols), 2, replace=False)
            img[y:y + bh, x:x + bw] = cols[int(a)]
            img[y + bh:y + 2 * bh, x:x + bw] = cols[int(b)]
    return img
