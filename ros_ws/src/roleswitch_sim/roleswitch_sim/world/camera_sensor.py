"""The camera sensor: of the geometric blob list, what the graph's camera path can read.

The engine's geometric sensor (MissionLab's DETECT_OBJECT) sees every pole within range,
through robots and nearer poles, at any size in the picture. The camera sensor keeps a
blob only when world_sim's renderer would paint it so that blob_detector reads it:
- its whole width lies inside the frame, at least `margin_px` painted columns from each
  side (the detector refuses a pole cut by a side; through a real camera's blur, mosaic
  and JPEG chroma a pole's colour reaches the side from farther in: measured per model);
- it is painted at least `min_pixels` columns wide and each of its bands at least that
  many rows tall, the smallest size the detector reads at >= 99 % on its own curve
  (tools vision_pole_curve, per camera model, in camera_sensor.yaml);
- nearer poles (robots carry theirs), and obstacles, leave a visible run of its columns
  at least that wide and, with a column each side, at least half the width its painted
  height implies (the detector's test: it refuses a pole under half its width for its
  height);
- no other pole (not SMALLER times farther) is painted in or next to its columns (at most
  `join_px` columns apart: through a real camera's blur, mosaic and JPEG the gap between
  two poles fills with their colours; measured per model) with a
  band of one of its colours in or next to the rows of that colour's band: the two bands
  touch, the detector's colour blobs join them, and it reads neither pole (joined by the
  nearer pole's middle band only, to any band of the farther, the nearer is still read
  while the joint middle band is no wider than the detector stacks with its end bands);
  two poles of the same code,
  band beside band, join into one wider pole that the detector reads: the sensor gives
  the nearer one, at the centre of the joined columns (a cluster of mines is seen);
and reads it as the detector does: the bearing of the visible run's centre column, the
range from the pole's painted height (rows rounded as the renderer paints them), times
(1 + e) with e of the camera model's measured residual error, drawn from a hash of the
iteration, robot, object and pose (no random stream is consumed, so a seed's run stays
one run). Columns and rows follow the renderer: pixel j covers [j, j + 1), edges rounded.
"""
from __future__ import annotations

import dataclasses
import datetime
import math
import os
import tempfile
from pathlib import Path

import numpy as np
import yaml

from roleswitch_robot.core.layout import R_STATUS, R_X, R_Y
from roleswitch_robot.core.percept import (
    KIND_BASE,
    KIND_ENEMY,
    KIND_MARKER,
    KIND_MINE,
    KIND_NAMES,
    KIND_ROBOT_ALIVE,
    KIND_ROBOT_DEAD,
)
from roleswitch_robot.core.rng import mix64
from roleswitch_robot.core.status import ALIVE

from .world_jit import njit
from .world_layout import (
    B_ID,
    B_KIND,
    B_RANGE,
    B_X,
    B_Y,
    ENEMY_WAIT,
    ID_BASE,
    ID_DEAD_POLE,
    ID_ENEMY,
    ID_MARKER0,
    ID_MINE0,
    K_ACTIVE,
    K_X,
    K_Y,
    M_STATE,
    M_X,
    M_Y,
    MINE_GROUND,
    N_WP,
    W_DEAD_POLE,
    W_EN_MODE,
    W_EN_X,
    W_EN_Y,
    W_ITER,
    W_POLE_X,
    W_POLE_Y,
    WP_BANDS_ENEMY,
    WP_BASE_X,
    WP_BASE_Y,
    WP_CAM_CX,
    WP_CAM_CY,
    WP_CAM_FOCAL,
    WP_CAM_JOIN,
    WP_CAM_MARGIN,
    WP_CAM_MIN_PX,
    WP_CAM_MOUNT,
    WP_CAM_RANGE_SIGMA,
    WP_CAM_WIDTH,
    WP_CAMERA,
    WP_POLE_BOTTOM,
    WP_POLE_RADIUS,
    WP_POLE_TOP,
)

CAMERA_SENSOR_FILE = Path(__file__).resolve().parent / "camera_sensor.yaml"
CAMERA_MODELS = ("ideal", "real_camera")      # the graph's cameras the sensor is measured for
NEAR = 0.05                 # [m] the renderer draws nothing nearer to the lens (vision.render.NEAR)
SMALLER = 2.0               # a pole this many times farther paints bands under half as tall: the
                            # detector's band cores (rows at least half as full) leave them out
BAND_BASE = 32              # a code's band colours packed in base 32 (palettes of up to 31 colours)
O_DEPTH, O_A, O_B, O_ID, O_KIND = 0, 1, 2, 3, 4   # rows of the occluder buffer
OCCLUDER_ROWS = 5
DEFAULT_MARGIN_PX = 1.0     # [px] a limits file without margin_px: the renderer's edge column
DEFAULT_JOIN_PX = 0.0       # [px] a limits file without join_px: poles join when their columns touch
OPTIONAL = {"margin_px": DEFAULT_MARGIN_PX, "join_px": DEFAULT_JOIN_PX}


class CameraSensorError(ValueError):
    """camera_sensor.yaml is malformed; the message names the file, the field and the value."""


@dataclasses.dataclass(frozen=True)
class CameraSensor:
    """A camera (pinhole, no tilt) and poles, and what its detector reads of them."""
    model: str                  # the camera model the limits were measured with
    width: int                  # [px]
    focal: float                # [px]
    cx: float                   # [px] principal point
    cy: float
    mount_height: float         # [m] lens above the floor
    pole_radius: float          # [m]
    pole_bottom: float          # [m] the lowest band's bottom above the floor
    pole_top: float             # [m]
    min_pixels: int             # [px] read at >= 99 % when its columns and each band's rows are this many
    range_sigma: float          # relative RMS of the read range beyond the painted rows' rounding
    band_colours: tuple[int, ...] = ()   # per kind ENEMY..ROBOT_DEAD: its bands' colours (pack_bands)
    margin_px: float = DEFAULT_MARGIN_PX   # [px] the whole pole this far inside each side of the frame
    join_px: float = DEFAULT_JOIN_PX       # [px] two poles at most this many columns apart join

    def row(self, wp: np.ndarray | None = None) -> np.ndarray:
        """A copy of the world parameter row `wp` (default: all zero) with this sensor on."""
        out = np.zeros(N_WP) if wp is None else wp.copy()
        self.into(out)
        return out

    def into(self, wp: np.ndarray) -> None:
        """Turn the camera sensor on in a world parameter row."""
        wp[WP_CAMERA] = 1.0
        wp[WP_CAM_WIDTH], wp[WP_CAM_FOCAL], wp[WP_CAM_CX], wp[WP_CAM_CY] = self.width, self.focal, self.cx, self.cy
        wp[WP_CAM_MOUNT], wp[WP_POLE_RADIUS] = self.mount_height, self.pole_radius
        wp[WP_POLE_BOTTOM], wp[WP_POLE_TOP] = self.pole_bottom, self.pole_top
        wp[WP_CAM_MIN_PX], wp[WP_CAM_RANGE_SIGMA], wp[WP_CAM_MARGIN] = \
            self.min_pixels, self.range_sigma, self.margin_px
        wp[WP_CAM_JOIN] = self.join_px
        for k, bands in enumerate(self.band_colours):
            wp[WP_BANDS_ENEMY + k] = bands


def without_camera(wp: np.ndarray) -> np.ndarray:
    """A copy of a world parameter row with the camera sensor off (the geometry alone)."""
    out = wp.copy()
    out[WP_CAMERA] = 0.0
    return out


def load_limits(path: Path = CAMERA_SENSOR_FILE) -> dict[str, dict[str, float]]:
    """{camera model: {min_pixels, range_sigma, margin_px, join_px}} from the sensor's file,
    checked (margin_px, the gap to the frame's side from which a pole is read, defaults to
    1 px; join_px, the gap up to which two poles join, to 0 px: touching)."""
    try:
        doc = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as e:
        raise CameraSensorError(f"{path}: cannot read: {e}") from None
    models = doc.get("models") if isinstance(doc, dict) else None
    if not isinstance(models, dict):
        raise CameraSensorError(f"{path}: field 'models': expected a mapping of camera models, got {models!r}")
    out = {}
    for name, v in models.items():
        if not isinstance(v, dict):
            raise CameraSensorError(f"{path}: field 'models.{name}': expected a mapping, got {v!r}")
        row = {}
        for key, lo, hi in (("min_pixels", 1, 100), ("range_sigma", 0.0, 0.5), ("margin_px", 0.0, 50.0),
                            ("join_px", 0.0, 50.0)):
            x = v.get(key, OPTIONAL.get(key))
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not lo <= x <= hi:
                raise CameraSensorError(f"{path}: field 'models.{name}.{key}': expected a number in [{lo}, {hi}], "
                                        f"got {x!r}")
            if key == "min_pixels" and x != int(x):
                raise CameraSensorError(f"{path}: field 'models.{name}.{key}': expected a whole number of pixels, "
                                        f"got {x!r}")
            row[key] = float(x)
        out[str(name)] = row
    return out


def camera_sensor(model: str = "ideal", camera=None, palette=None, path: Path = CAMERA_SENSOR_FILE) -> CameraSensor:
    """The camera sensor of world_sim's camera (`camera`, default roleswitch_robot's
    Camera()) and poles (`palette`) with the limits measured for camera model `model`."""
    from roleswitch_robot.vision import Camera, load_palette
    camera = camera or Camera()
    palette = palette or load_palette()
    if camera.tilt != 0.0 or any(camera.distortion):
        raise ValueError("camera sensor: only an untilted pinhole camera is modelled")
    limits = load_limits(path)
    if model not in limits:
        raise ValueError(f"camera sensor: no limits for camera model {model!r} in {path}; "
                         f"measured: {', '.join(limits)} (tools vision_pole_curve --write)")
    lim = limits[model]
    names = [c.name for c in palette.colours]
    colours = tuple(pack_bands([1 + names.index(c) for c in palette.codes[kind]]) if kind in palette.codes else 0
                    for kind in KIND_NAMES[KIND_ENEMY:KIND_ROBOT_DEAD + 1])
    return CameraSensor(model=model, width=camera.width, focal=camera.fx, cx=camera.cx, cy=camera.cy,
                        mount_height=camera.mount_height, pole_radius=palette.radius,
                        pole_bottom=palette.base_height, pole_top=palette.base_height + palette.pole_height,
                        min_pixels=int(lim["min_pixels"]), range_sigma=lim["range_sigma"], band_colours=colours,
                        margin_px=lim["margin_px"], join_px=lim["join_px"])


def write_limits(path: Path, limits: dict[str, dict[str, float]], command: str,
                 vision_versions: dict[str, str]) -> None:
    """Store measured limits with the camera path's behaviour version each was measured
    through (experiments.provenance.version.vision_version: the caller's, so that world/
    imports nothing above it); atomic: a temp file renamed over the old one."""
    doc = {"measured_by": command, "date": datetime.date.today().isoformat(),
           "vision_version": {m: vision_versions[m] for m in limits},
           "models": {m: {"min_pixels": int(v["min_pixels"]), "range_sigma": float(v["range_sigma"]),
                          **{k: float(v.get(k, d)) for k, d in OPTIONAL.items()}}
                      for m, v in limits.items()}}
    text = ("# The camera sensor's limits (world/camera_sensor.py), per camera model: the smallest pole\n"
            "# size [px: painted columns and rows per band] the detector reads at >= 99 %, and the\n"
            "# relative RMS of its range beyond the rounding of the painted rows, and the gap [px] to\n"
            "# the frame's side from which every pole is read at >= 99 %, and the gap [px] between two\n"
            "# poles up to which their bands join (the camera reads both of under half of such pairs).\n"
            "# Written by: rs_run roleswitch_sim tools vision_pole_curve --write FILE\n"
            + yaml.safe_dump(doc, sort_keys=False))
    fd, tmp = tempfile.mkstemp(dir=Path(path).parent, prefix=".camera_sensor.")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)


@njit
def read_range(d: float, depth: float, wp: np.ndarray) -> float:
    """The range the detector reads from a pole `depth` ahead (d away) as painted: its top
    and bottom rows rounded, as the renderer paints them."""
    painted = max(_row(wp[WP_POLE_BOTTOM], depth, wp) - _row(wp[WP_POLE_TOP], depth, wp), 1.0)
    return d * (wp[WP_CAM_FOCAL] * (wp[WP_POLE_TOP] - wp[WP_POLE_BOTTOM]) / depth) / painted


@njit
def _row(z: float, depth: float, wp: np.ndarray) -> float:
    """The row edge the renderer paints height z [m] of a pole `depth` ahead at (rounded)."""
    return np.rint(wp[WP_CAM_CY] - wp[WP_CAM_FOCAL] * (z - wp[WP_CAM_MOUNT]) / depth)


@njit
def _span(depth: float, lateral: float, r: float, wp: np.ndarray) -> tuple[float, float]:
    """The columns [a, b) the renderer paints an upright cylinder of radius r in."""
    f = wp[WP_CAM_FOCAL]
    u = wp[WP_CAM_CX] - f * lateral / depth
    half = f * r / depth
    return np.rint(u - half), np.rint(u + half)


@njit
def occluder_capacity(n_robots: int, n_markers: int, n_mines: int, n_obstacles: int, wp: np.ndarray) -> int:
    """Columns of the occluder buffer a robot of such a world needs (0: the sensor is off)."""
    return n_robots + n_markers + n_mines + n_obstacles + 4 if wp[WP_CAMERA] > 0.0 else 0


@njit
def column_capacity(wp: np.ndarray) -> int:
    """Length of the column buffer (0: the sensor is off)."""
    return int(wp[WP_CAM_WIDTH]) + 2 if wp[WP_CAMERA] > 0.0 else 0


@njit
def _add(occ, n, rx, ry, c, s, ox, oy, r, oid, kind, wp) -> int:
    dx, dy = ox - rx, oy - ry
    depth, lateral = dx * c + dy * s, dy * c - dx * s
    if depth - r <= NEAR or n >= occ.shape[1]:
        return n
    a, b = _span(depth, lateral, r, wp)
    if b <= 0.0 or a >= wp[WP_CAM_WIDTH]:
        return n
    occ[O_DEPTH, n], occ[O_A, n], occ[O_B, n], occ[O_ID, n], occ[O_KIND, n] = depth, a, b, oid, kind
    return n + 1


@njit
def occluders_into(i, R, M, K, k_hi, Wb, obstacles, wp, c, s, occ) -> int:
    """Every pole and obstacle world_sim paints in robot i's picture (all but its own
    pole), as columns [a, b) at a depth; obstacles get ids -1, -2, ... Returns the count."""
    rx, ry, r = R[i, R_X], R[i, R_Y], wp[WP_POLE_RADIUS]
    n = 0
    if Wb[W_EN_MODE] != ENEMY_WAIT:
        n = _add(occ, n, rx, ry, c, s, Wb[W_EN_X], Wb[W_EN_Y], r, ID_ENEMY, KIND_ENEMY, wp)
    n = _add(occ, n, rx, ry, c, s, wp[WP_BASE_X], wp[WP_BASE_Y], r, ID_BASE, KIND_BASE, wp)
    if Wb[W_DEAD_POLE] > 0.0:
        n = _add(occ, n, rx, ry, c, s, Wb[W_POLE_X], Wb[W_POLE_Y], r, ID_DEAD_POLE, KIND_ROBOT_DEAD, wp)
    for j in range(R.shape[0]):
        if j != i:
            kind = KIND_ROBOT_ALIVE if R[j, R_STATUS] == ALIVE else KIND_ROBOT_DEAD
            n = _add(occ, n, rx, ry, c, s, R[j, R_X], R[j, R_Y], r, j + 1, kind, wp)
    for k in range(k_hi):
        if K[k, K_ACTIVE] > 0.0:
            n = _add(occ, n, rx, ry, c, s, K[k, K_X], K[k, K_Y], r, ID_MARKER0 + k, KIND_MARKER, wp)
    for m in range(M.shape[0]):
        if M[m, M_STATE] == MINE_GROUND:
            n = _add(occ, n, rx, ry, c, s, M[m, M_X], M[m, M_Y], r, ID_MINE0 + m, KIND_MINE, wp)
    for o in range(obstacles.shape[0]):
        n = _add(occ, n, rx, ry, c, s, obstacles[o, 0], obstacles[o, 1], obstacles[o, 2], -1.0 - o, -1.0, wp)
    return n


@njit
def band_rows(depth: float, wp: np.ndarray) -> float:
    """The fewest rows the renderer paints any of a pole's three bands in, `depth` ahead."""
    z0, z3 = wp[WP_POLE_BOTTOM], wp[WP_POLE_TOP]
    fewest = np.inf
    below = _row(z0, depth, wp)
    for k in range(1, 4):
        above = _row(z0 + k * (z3 - z0) / 3.0, depth, wp)
        fewest = min(fewest, below - above)
        below = above
    return fewest


def pack_bands(colours: list[int]) -> int:
    """A code's three band colours (1 + palette index, top to bottom) as one number."""
    if not all(1 <= c < BAND_BASE for c in colours) or len(colours) != 3:
        raise ValueError(f"camera sensor: three band colours in 1..{BAND_BASE - 1} expected, got {colours}")
    return sum(c * BAND_BASE ** k for k, c in enumerate(colours))


@njit
def _band_colour(kind: float, band: int, wp: np.ndarray) -> int:
    """The colour (1 + palette index; 0 none) of band `band` (0 the top) of a kind's pole."""
    k = int(kind)
    if k < KIND_ENEMY or k > KIND_ROBOT_DEAD:
        return 0
    return (int(wp[WP_BANDS_ENEMY + k - KIND_ENEMY]) // BAND_BASE ** band) % BAND_BASE


@njit
def _band_span(depth: float, band: int, wp: np.ndarray) -> tuple[float, float]:
    """The rows [top, bottom) the renderer paints band `band` (0 the top one) in."""
    z0, z3 = wp[WP_POLE_BOTTOM], wp[WP_POLE_TOP]
    h = (z3 - z0) / 3.0
    return _row(z3 - band * h, depth, wp), _row(z3 - (band + 1) * h, depth, wp)


@njit
def implied_width(depth: float, wp: np.ndarray) -> float:
    """The width [px] the detector expects of a pole painted as tall as one `depth` ahead
    (its rows times the pole's width-to-height ratio): it refuses one whose widest band
    is under half of it, less a column each side (2 w + 2 < implied)."""
    rows = _row(wp[WP_POLE_BOTTOM], depth, wp) - _row(wp[WP_POLE_TOP], depth, wp)
    return rows * 2.0 * wp[WP_POLE_RADIUS] / (wp[WP_POLE_TOP] - wp[WP_POLE_BOTTOM])


@njit
def painted_size(depth: float, lateral: float, wp: np.ndarray) -> float:
    """The fewer of the columns and of any band's rows a pole `depth` ahead and `lateral`
    to the left is painted in (the sensor's size test)."""
    a, b = _span(depth, lateral, wp[WP_POLE_RADIUS], wp)
    return min(b - a, band_rows(depth, wp))


@njit
def _aligned(depth: float, odepth: float, wp: np.ndarray) -> bool:
    """Each band of a pole `depth` ahead overlaps, in rows, the same band of one `odepth` ahead."""
    for p in range(3):
        t0, b0 = _band_span(depth, p, wp)
        t1, b1 = _band_span(odepth, p, wp)
        if not (t0 < b1 and t1 < b0):
            return False
    return True


@njit
def _beside(o: int, a: float, b: float, depth: float, oid: float, occ, wp: np.ndarray) -> bool:
    """Occluder o is another pole, in or next to columns [a, b) (at most join_px columns
    apart), not SMALLER times farther."""
    join = wp[WP_CAM_JOIN]
    return occ[O_ID, o] != oid and occ[O_KIND, o] >= 0.0 and occ[O_A, o] <= b + join and occ[O_B, o] >= a - join and \
        occ[O_DEPTH, o] <= SMALLER * depth


@njit
def _joins(o: int, depth: float, kind: float, occ, wp: np.ndarray) -> bool:
    """Occluder o has the same code, band beside band: the detector reads the two as one."""
    return occ[O_KIND, o] == kind and _aligned(depth, occ[O_DEPTH, o], wp)


@njit
def _readable(o: int, occ, n_occ: int, cols, wp: np.ndarray) -> bool:
    """Occluder o shows a run of its own columns wide enough to read (nearer poles hide the rest)."""
    lo, hi = max(0, int(occ[O_A, o])), min(int(wp[WP_CAM_WIDTH]), int(occ[O_B, o]))
    return lo < hi and _visible_run(lo, hi, occ[O_DEPTH, o], occ[O_ID, o], occ, n_occ, cols)[1] >= wp[WP_CAM_MIN_PX]


@njit
def _joined(a: float, b: float, depth: float, oid: float, kind: float, occ, n_occ: int,
            wp: np.ndarray) -> tuple[float, float]:
    """Columns [a, b) widened by every pole of the same code, band beside band, that they
    touch: the one wider pole the detector reads (in the frame)."""
    lo, hi = a, b
    for o in range(n_occ):
        if _beside(o, a, b, depth, oid, occ, wp) and _joins(o, depth, kind, occ, wp):
            lo, hi = min(lo, occ[O_A, o]), max(hi, occ[O_B, o])
    return max(lo, 0.0), min(hi, wp[WP_CAM_WIDTH])


@njit
def _merges(a: float, b: float, depth: float, oid: float, kind: float, occ, n_occ: int, cols, wp: np.ndarray) -> bool:
    """Another pole in or next to columns [a, b), not SMALLER times farther, with at least
    a readable run of its own columns in sight (nearer poles hide the rest), and a band of
    one of this pole's colours touching the rows of this pole's band of that colour: an end
    band (the chains break), or its middle band when the other pole is the nearer or the
    joint blob is too wide to stack (_too_wide). A pole
    of the same code, band beside band, joins this one instead (_joined): only the nearer
    of the two is read."""
    for o in range(n_occ):
        if not _beside(o, a, b, depth, oid, occ, wp):
            continue
        okind, odepth = occ[O_KIND, o], occ[O_DEPTH, o]
        if _joins(o, depth, kind, occ, wp):
            if (odepth < depth or (odepth == depth and occ[O_ID, o] < oid)) and _readable(o, occ, n_occ, cols, wp):
                return True
            continue
        broken = False
        for p in range(3):
            colour = _band_colour(kind, p, wp)
            for q in range(3):
                if colour > 0 and _band_colour(okind, q, wp) == colour:
                    t0, b0 = _band_span(depth, p, wp)
                    t1, b1 = _band_span(odepth, q, wp)
                    if t0 <= b1 and t1 <= b0:
                        # an end band joined breaks the chain; this pole's middle band joined
                        # with a farther pole's band keeps the joint blob unless it is too
                        # wide to stack with this pole's end bands
                        broken = broken or p != 1 or odepth <= depth or \
                            _too_wide(a, b, depth, o, q, occ, n_occ, wp)
        if broken and _readable(o, occ, n_occ, cols, wp):
            return True
    return False


@njit
def _too_wide(a: float, b: float, depth: float, o: int, q: int, occ, n_occ: int, wp: np.ndarray) -> bool:
    """The middle band of this pole (columns [a, b)) joined with band q of the farther pole
    o (with o's cluster: the poles of its code beside it, _joined) is too wide for the
    detector to stack it with this pole's end bands (its stacking test: widths within 1.7
    times + 2 px). The detector trims a blob's columns that hold under half the rows of its
    tallest column, so o's columns count only if its band q is at least half as tall."""
    odepth = occ[O_DEPTH, o]
    t0, b0 = _band_span(depth, 1, wp)
    t1, b1 = _band_span(odepth, q, wp)
    if 2.0 * (b1 - t1) < b0 - t0:
        return False
    oa, ob = _joined(occ[O_A, o], occ[O_B, o], odepth, occ[O_ID, o], occ[O_KIND, o], occ, n_occ, wp)
    return max(b, ob) - max(min(a, oa), 0.0) > 1.7 * (b - a) + 2.0


@njit
def _visible_run(a: int, b: int, depth: float, oid: float, occ, n_occ: int, cols) -> tuple[int, int]:
    """The longest run of columns [a, b) that no nearer occluder covers: (start, length)."""
    for u in range(a, b):
        cols[u] = 1
    for o in range(n_occ):
        if occ[O_DEPTH, o] < depth and occ[O_ID, o] != oid:
            for u in range(max(a, int(occ[O_A, o])), min(b, int(occ[O_B, o]))):
                cols[u] = 0
    best0, best, run0, run = a, 0, a, 0
    for u in range(a, b):
        if cols[u] > 0:
            if run == 0:
                run0 = u
            run += 1
            if run > best:
                best0, best = run0, run
        else:
            run = 0
    return best0, best


@njit
def _unit_noise(it: float, i: int, oid: float, rx: float, ry: float) -> float:
    """A draw of mean 0, variance 1 (uniform) fixed by iteration, robot, object and pose."""
    z = mix64(np.uint64(int(it)) * np.uint64(0x9E3779B97F4A7C15) ^ np.uint64(i * 7919 + int(oid) + 1_000_003)
              ^ np.uint64(int(abs(rx) * 1000.0)) << np.uint64(20) ^ np.uint64(int(abs(ry) * 1000.0)))
    return (float(z >> np.uint64(11)) / 9007199254740992.0 - 0.5) * 3.4641016151377544


@njit
def camera_reads(i, R, M, K, k_hi, Wb, obstacles, wp, c, s, blobs, n, occ, cols) -> int:
    """Keep, in place, the blobs (rows kind, x, y, range, id; sensing's buffer) of robot i
    that its camera's detector reads, with the bearing and range it reads. Returns the count."""
    r, f, width = wp[WP_POLE_RADIUS], wp[WP_CAM_FOCAL], wp[WP_CAM_WIDTH]
    min_px, margin, sigma = wp[WP_CAM_MIN_PX], wp[WP_CAM_MARGIN], wp[WP_CAM_RANGE_SIGMA]
    n_occ = occluders_into(i, R, M, K, k_hi, Wb, obstacles, wp, c, s, occ)
    kept = 0
    for j in range(n):
        depth, lateral = blobs[B_X, j], blobs[B_Y, j]
        if depth - r <= NEAR or band_rows(depth, wp) < min_px:
            continue
        a, b = _span(depth, lateral, r, wp)
        if a < margin or b > width - margin or b - a < min_px:
            continue
        if _merges(a, b, depth, blobs[B_ID, j], blobs[B_KIND, j], occ, n_occ, cols, wp):
            continue
        start, run = _visible_run(int(a), int(b), depth, blobs[B_ID, j], occ, n_occ, cols)
        if run < min_px or 2.0 * run + 2.0 < implied_width(depth, wp):
            continue
        lo, hi = _joined(float(start), float(start + run), depth, blobs[B_ID, j], blobs[B_KIND, j], occ, n_occ, wp)
        bearing = math.atan2(wp[WP_CAM_CX] - 0.5 * (lo + hi), f)
        rng = read_range(blobs[B_RANGE, j], depth, wp)
        if sigma > 0.0:
            rng *= 1.0 + sigma * _unit_noise(Wb[W_ITER], i, blobs[B_ID, j], R[i, R_X], R[i, R_Y])
        blobs[B_KIND, kept], blobs[B_ID, kept] = blobs[B_KIND, j], blobs[B_ID, j]
        blobs[B_X, kept], blobs[B_Y, kept] = rng * math.cos(bearing), rng * math.sin(bearing)
        blobs[B_RANGE, kept] = rng
        kept += 1
    return kept

