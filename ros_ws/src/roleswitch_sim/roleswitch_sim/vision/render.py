"""What a robot's camera sees: a BGR image of barcode poles and obstacles (numpy/OpenCV).

Poles and obstacle cylinders are painted far to near (so nearer ones occlude), each as
the rectangles its silhouette projects to through the pinhole `Camera`, over a
precomputed floor/wall background. Optional effects: brightness scale, Gaussian blur,
sensor noise (drawn from a seeded generator, so a seed gives the same frames), and a real
camera's degradations (`camera_model.CameraModel`: blur, Bayer, white balance, JPEG, ...).
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence

import cv2
import numpy as np

from roleswitch_robot.vision.camera import Camera
from roleswitch_robot.vision.palette import Palette

from .camera_model import CameraModel, degrade

OBSTACLE_HEIGHT = 1.0        # [m] obstacles stand taller than a pole (0.75 m): a pole behind one is hidden
OBSTACLE_BGR = (90, 90, 96)
FLOOR_BGR = (60, 64, 70)
WALL_BGR = (170, 172, 175)
NEAR = 0.05                  # [m] nearer than this to the lens: not drawn


@dataclasses.dataclass(frozen=True)
class Pole:
    kind: str                # a kind of the palette's code table
    x: float                 # [m] world frame
    y: float


SENSOR_NOISE = 2.0     # [grey levels] world_sim's default image noise (its image_noise parameter)


@dataclasses.dataclass
class Effects:
    brightness: float = 1.0  # multiplies every pixel
    blur_sigma: float = 0.0  # [px] Gaussian blur
    noise_sigma: float = 0.0  # [grey levels] additive Gaussian noise
    seed: int = 0


class Renderer:
    """supersample k > 1 paints at k times the resolution and averages down (INTER_AREA):
    pole edges and band boundaries then cover pixels partly, as through a real lens and
    sensor, instead of whole pixels; floor / wall: the background's colours."""

    def __init__(self, palette: Palette, camera: Camera = Camera(), effects: Effects | None = None,
                 model: CameraModel | None = None, supersample: int = 1, floor_bgr=FLOOR_BGR,
                 wall_bgr=WALL_BGR) -> None:
        if not (isinstance(supersample, int) and 1 <= supersample <= 8):
            raise ValueError(f"Renderer: supersample must be an integer in 1..8, got {supersample!r}")
        self.palette, self.out_camera, self.supersample = palette, camera, supersample
        self.camera = camera if supersample == 1 else dataclasses.replace(
            camera, width=camera.width * supersample, height=camera.height * supersample,
            centre=None if camera.centre is None else (camera.centre[0] * supersample, camera.centre[1] * supersample))
        self.floor_bgr, self.wall_bgr = tuple(floor_bgr), tuple(wall_bgr)
        self.effects = effects or Effects()
        self.model = model or CameraModel()
        self._bands = {kind: [palette.colour(c).bgr for c in code] for kind, code in palette.codes.items()}
        self._background = self._make_background()
        self._rng = np.random.default_rng(self.effects.seed)
        self._noise = None

    def _make_background(self) -> np.ndarray:
        cam = self.camera
        img = np.empty((cam.height, cam.width, 3), np.uint8)
        horizon = cam.cy - cam.fy * math.tan(cam.tilt)    # the row of the horizon
        rows = np.arange(cam.height)[:, None]
        img[:] = np.where(rows[..., None] < horizon, np.array(self.wall_bgr, np.uint8), np.array(self.floor_bgr, np.uint8))
        return img

    def _rect(self, img: np.ndarray, u0: float, u1: float, v0: float, v1: float, bgr) -> None:
        h, w = img.shape[:2]
        a, b = max(0, int(round(u0))), min(w, int(round(u1)))
        c, d = max(0, int(round(v0))), min(h, int(round(v1)))
        if a < b and c < d:
            img[c:d, a:b] = bgr

    def render(self, x: float, y: float, theta: float, poles: Iterable[Pole],
               obstacles: np.ndarray | Sequence = (), frame: tuple[int, ...] | None = None) -> np.ndarray:
        """The image of a camera on a robot at (x, y, theta) in the world frame. `frame`
        (e.g. (iteration, robot)) fixes the noise of that frame: rendering it again gives
        the same image (otherwise each call draws the next noise)."""
        p = self.palette
        ct, st = math.cos(theta), math.sin(theta)
        items = []      # (depth X, pole kind or None for an obstacle, lateral Y, radius)
        for pole in poles:
            dx, dy = pole.x - x, pole.y - y
            items.append((dx * ct + dy * st, pole.kind, -dx * st + dy * ct, p.radius))
        for ox, oy, r in np.asarray(obstacles, dtype=float).reshape(-1, 3):
            dx, dy = ox - x, oy - y
            items.append((dx * ct + dy * st, None, -dx * st + dy * ct, r))
        img = self._background.copy()
        for X, kind, Y, r in sorted(items, key=lambda t: -t[0]):
            if X - r <= NEAR:
                continue
            if kind is None:
                self._draw(img, X, Y, r, ((0.0, OBSTACLE_HEIGHT, OBSTACLE_BGR),))
            else:
                bh, z0 = p.band_height, p.base_height
                bands = self._bands[kind]
                self._draw(img, X, Y, r, [(z0 + (2 - k) * bh, z0 + (3 - k) * bh, bands[k]) for k in range(3)])
        if self.supersample > 1:
            img = cv2.resize(img, (self.out_camera.width, self.out_camera.height), interpolation=cv2.INTER_AREA)
        img = self._effects(img, frame)
        if not self.model.ideal:
            rng = self._rng if frame is None else np.random.default_rng((self.effects.seed, 7, *frame))
            img = degrade(img, self.model, rng, self.out_camera)
        return img

    def _draw(self, img, X, Y, r, spans) -> None:
        cam = self.camera
        zs = [z for span in spans for z in span[:2]]
        mid = cam.project(X, Y, 0.5 * (min(zs) + max(zs)))
        if mid is None:
            return
        u, _, depth = mid
        half = cam.fx * r / depth
        if u + half < 0 or u - half > cam.width:
            return
        for z0, z1, bgr in spans:
            top, bot = cam.project(X, Y, z1), cam.project(X, Y, z0)
            if top is None or bot is None:
                continue
            self._rect(img, u - half, u + half, top[1], bot[1], bgr)

    def _effects(self, img: np.ndarray, frame: tuple[int, ...] | None = None) -> np.ndarray:
        e = self.effects
        if e.brightness != 1.0:
            img = cv2.convertScaleAbs(img, alpha=e.brightness)
        if e.blur_sigma > 0:
            img = cv2.GaussianBlur(img, (0, 0), e.blur_sigma)
        if e.noise_sigma > 0:
            if self._noise is None:    # one big noise field, sampled at a random offset per frame
                h, w = img.shape[:2]
                noise = self._rng.normal(0.0, e.noise_sigma, (2 * h, 2 * w, 3)).astype(np.int16)
                # kept as its positive and negative parts: a saturating add then subtract is
                # clip(img + noise, 0, 255) exactly (one of the two is 0 at every pixel), in C
                self._noise = (np.clip(noise, 0, 255).astype(np.uint8), np.clip(-noise, 0, 255).astype(np.uint8))
            h, w = img.shape[:2]
            rng = self._rng if frame is None else np.random.default_rng((self.effects.seed, *frame))
            oy, ox = int(rng.integers(0, h)), int(rng.integers(0, w))
            up, down = (n[oy:oy + h, ox:ox + w] for n in self._noise)
            img = cv2.subtract(cv2.add(img, up), down)
        return img


def world_poles(worlds, b: int, i: int) -> list[Pole]:
    """The poles of world b as robot i's camera could see them (all but its own): the
    enemy while it is out, the base, the operator's dead-robot pole, the other robots
    (alive or dead), active markers and mines on the ground."""
    spec = worlds.spec
    out = [Pole("BASE", spec.base_x, spec.base_y)]
    if worlds.enemy_active(b):
        out.append(Pole("ENEMY", *worlds.enemy_pose(b)))
    pole, px, py = worlds.dead_pole(b)
    if pole:
        out.append(Pole("ROBOT_DEAD", px, py))
    poses, alive = worlds.robot_poses(b), worlds.alive(b)
    for j in range(worlds.N):
        if j != i:
            out.append(Pole("ROBOT_ALIVE" if alive[j] else "ROBOT_DEAD", poses[j, 0], poses[j, 1]))
    for _, x, y in worlds.active_markers(b):
        out.append(Pole("MARKER", x, y))
    for x, y in worlds.ground_mines(b):
        out.append(Pole("MINE", x, y))
    return out


def render_robot_view(renderer: Renderer, worlds, b: int, i: int) -> np.ndarray:
    """Robot i's camera image in world b; its noise is fixed by (iteration, i), so a
    re-sent frame is the same image and a lockstep run does not depend on re-sends."""
    x, y, th = worlds.robot_poses(b)[i]
    return renderer.render(x, y, th, world_poles(worlds, b, i), worlds.obstacles,
                           frame=(int(worlds.iteration[b]), i))
