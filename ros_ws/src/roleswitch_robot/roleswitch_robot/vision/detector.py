"""The Cognachrome-like barcode detector: BGR image -> decoded poles with bearing and range.

1. segment: HSV, then one bit per palette colour from three per-channel lookup tables
   (a colour's HSV box is the AND of its three channel intervals);
2. bands: connected components of each colour, trimmed to their core (the rows and
   columns at least half as full as the fullest: demosaicing fringes do not stretch them),
   kept when big and rectangular enough; the thin strips a blurred boundary paints in a
   third colour between two bands, and slivers under a pole's end, are dropped;
3. poles: bands stacked on top of each other (touching or up to 2 px apart, overlapping
   columns, similar widths, another colour) chained top to bottom; exactly three in a
   chain, none branching;
4. decode the chain's colours with the code table; unknown codes are rejected, so are
   poles touching the left or right border (possibly cut: the column is unreliable) and
   bands of very unequal heights, and (unless `read_cut_ends`) poles cut at the top or
   bottom. With `read_cut_ends`, a pole so near that an end band leaves the frame is read
   when all three colours show and the middle band is whole;
5. bearing from the chain's centre column, range from its apparent height (top and bottom
   ends found to a tenth of a pixel where the colour is halfway to the background, then
   back-projected through the camera, so any tilt is handled; the middle band alone for a
   pole cut at the top or bottom, with half the confidence);
6. poles too small for the band shapes (4-8 px wide under a Bayer mosaic or a JPEG) are
   read from the colour profile down their column (small_poles), seeded by the small
   bands no pole took;
7. reads much fainter than the colours right beside them are dropped: JPEG ringing's
   copies of a pole, in the complementary code (small_poles.ringing_ghost).
"""
from __future__ import annotations

import bisect
import dataclasses
import math
from pathlib import Path

import cv2
import numpy as np

from .camera import Camera
from .palette import Palette, load_palette
from .small_poles import SMALL_BAND_PX, ProfileRead, ProfileReader, chroma, ringing_ghost


class ImageError(ValueError):
    """The image is not a BGR uint8 array of the camera's size (the message says what it is)."""


@dataclasses.dataclass(frozen=True)
class Detection:
    kind: str                           # palette code kind: ENEMY, BASE, MINE, ...
    code: tuple[str, str, str]          # band colours, top to bottom
    bearing: float                      # [rad] CCW positive, 0 = optical axis
    range: float                        # [m] horizontal distance to the pole's axis
    box: tuple[int, int, int, int]      # x, y, w, h [px]
    area: int                           # [px] coloured pixels of the three bands
    confidence: float                   # 0..1: how rectangular and even the bands are


@dataclasses.dataclass(frozen=True)
class _Band:
    colour: int
    x: int           # the core of the blob: the rows and columns at least half as full as its fullest
    y: int
    w: int
    h: int
    area: int
    top: float       # [px] sub-pixel upper and lower edges (a partly filled edge row counts its fraction)
    bottom: float


def check_image(image: object, camera: Camera) -> np.ndarray:
    if not isinstance(image, np.ndarray):
        raise ImageError(f"expected a numpy array (BGR image), got {type(image).__name__}")
    if image.dtype != np.uint8:
        raise ImageError(f"expected dtype uint8, got {image.dtype}")
    if image.ndim != 3 or image.shape[2] != 3:
        raise ImageError(f"expected shape (H, W, 3) BGR, got {image.shape}")
    if image.shape[:2] != (camera.height, camera.width):
        raise ImageError(f"image is {image.shape[1]}x{image.shape[0]}, the camera is {camera.width}x{camera.height}")
    return image


class BarcodeDetector:
    """`BarcodeDetector.from_yaml(path).detect(image_bgr, camera)` -> list[Detection]."""

    def __init__(self, palette: Palette, min_band_area: int = 3, min_fill: float = 0.55,
                 max_height_ratio: float = 2.0, read_cut_ends: bool = False, min_width_px: float = 0.0) -> None:
        """read_cut_ends: also read a pole whose top or bottom band leaves the frame (all
        three colours seen, the middle band whole; range from the middle band). Off by
        default: a partial pole is rejected. The robot's blob_detector turns it on, or a
        forager would lose a mine pole in the last half metre before its electromagnet.
        min_width_px: refuse a pole whose width in the image, from its read range, is under
        this [px] (0: none), a camera's floor below which it reads a pole only some of the
        time (a written alternative; docs/PERFORMANCE.md §3)."""
        if not (math.isfinite(min_width_px) and min_width_px >= 0.0):
            raise ValueError(f"min_width_px must be a finite number >= 0, got {min_width_px!r}")
        self.palette = palette
        self.read_cut_ends = read_cut_ends
        self.min_width_px = float(min_width_px)
        self.min_band_area = min_band_area
        self.min_fill = min_fill
        self.max_height_ratio = max_height_ratio
        self._lut = [np.zeros((1, 256), np.uint8) for _ in range(3)]
        for bit, c in enumerate(palette.colours):
            for ch in range(3):
                self._lut[ch][0, c.hsv_low[ch]:c.hsv_high[ch] + 1] |= np.uint8(1 << bit)
        self._names = [c.name for c in palette.colours]
        self._profile = ProfileReader(palette)
        self._vertical3 = np.ones((3, 1), np.uint8)
        self._horizontal = np.ones((1, 16), np.uint8)

    @classmethod
    def from_yaml(cls, path: str | Path | None = None, **kw) -> BarcodeDetector:
        return cls(load_palette(path), **kw)

    def segment(self, image_bgr: np.ndarray) -> np.ndarray:
        """Per-pixel colour bits (bit k = palette colour k)."""
        h, s, v = cv2.split(cv2.cvtColor(image_bgr, cv2.COLOR_BGR2HSV))
        bits = cv2.bitwise_and(cv2.LUT(h, self._lut[0]), cv2.LUT(s, self._lut[1]))
        return cv2.bitwise_and(bits, cv2.LUT(v, self._lut[2]))

    def _bands(self, bits: np.ndarray) -> list[_Band]:
        present = int(np.bitwise_or.reduce(bits, axis=None)) if bits.size else 0
        out = []
        for k in range(len(self._names)):
            if not present >> k & 1:
                continue
            mask = self._without_lines(cv2.bitwise_and(bits, 1 << k))
            # outer contours: ~30x faster than connectedComponentsWithStats at this size
            contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
            for c in contours:
                x, y, w, h = cv2.boundingRect(c)
                if w * h < self.min_band_area:
                    continue
                band = self._core(k, mask[y:y + h, x:x + w], x, y)
                if band is not None:
                    out.append(band)
        return out

    def _without_lines(self, mask: np.ndarray) -> np.ndarray:
        """The mask without long thin horizontal lines: a demosaiced or JPEG-coded edge
        between a dark floor and a bright wall paints the horizon 1-2 px tall in a palette
        colour across the image, and where it touches a pole's band of that colour the
        band's core became the line. No band of a pole within range is so thin and so
        wide (bands are >= 3 px tall out to 8 m; a band 16 px wide is within 4 m)."""
        tall = cv2.morphologyEx(mask, cv2.MORPH_OPEN, self._vertical3)     # pixels in vertical runs >= 3
        thin = cv2.subtract(mask, tall)
        line = cv2.morphologyEx(thin, cv2.MORPH_OPEN, self._horizontal)    # ... and horizontal runs >= 16
        return cv2.subtract(mask, line) if cv2.countNonZero(line) else mask

    def _core(self, k: int, roi: np.ndarray, x: int, y: int) -> _Band | None:
        """The band inside a blob's bounding box without its fringe: a demosaiced or
        blurred edge adds stray pixels of the colour beside the neighbouring band, which
        would stretch the box over it and break the stacking test."""
        rows, cols = np.count_nonzero(roi, axis=1), np.count_nonzero(roi, axis=0)
        r_in, c_in = np.flatnonzero(2 * rows >= rows.max()), np.flatnonzero(2 * cols >= cols.max())
        r0, r1, c0, c1 = int(r_in[0]), int(r_in[-1]) + 1, int(c_in[0]), int(c_in[-1]) + 1
        w, h = c1 - c0, r1 - r0
        area = int(np.count_nonzero(roi[r0:r1, c0:c1]))
        if area < self.min_band_area or area < self.min_fill * w * h:
            return None
        full = float(rows[r0:r1].max())
        top = y + r0 - (rows[r0 - 1] / full if r0 > 0 else 0.0)
        bottom = y + r1 + (rows[r1] / full if r1 < len(rows) else 0.0)
        return _Band(k, x + c0, y + r0, w, h, area, float(top), float(bottom))

    @staticmethod
    def _stacked(a: _Band, b: _Band) -> bool:
        """b sits directly under a: rows touching or a small gap apart (blur and demosaicing
        leave unclassified pixels between bands), overlapping columns, similar widths, and
        another colour (a code's adjacent bands always differ: without this a far pole's top
        band, 2 px tall, would also reach past the middle band to the bottom one)."""
        if a.colour == b.colour or abs(b.y - (a.y + a.h)) > max(3, a.h // 4 + 1):
            return False
        overlap = min(a.x + a.w, b.x + b.w) - max(a.x, b.x)
        return overlap >= 0.6 * min(a.w, b.w) and max(a.w, b.w) <= 1.7 * min(a.w, b.w) + 2

    @staticmethod
    def _pairs(bands: list[_Band], test, reach: int) -> tuple[list[list[int]], list[list[int]]]:
        """(below, above): below[i] the bands j with test(bands[i], bands[j]), above[j] the
        same pairs seen from j. Looked for only among the bands whose top row lies within
        reach + h/4 rows of band i's bottom (h its height: the widest gap or overlap either
        test allows), found by row in a sorted list, not n^2."""
        order = sorted(range(len(bands)), key=lambda k: bands[k].y)
        ys = [bands[k].y for k in order]
        below: list[list[int]] = [[] for _ in bands]
        for i, a in enumerate(bands):
            end = a.y + a.h
            slack = reach + a.h // 4
            for j in order[bisect.bisect_left(ys, end - slack):bisect.bisect_right(ys, end + slack)]:
                if j != i and test(a, bands[j]):
                    below[i].append(j)
        above: list[list[int]] = [[] for _ in bands]
        for i, js in enumerate(below):
            for j in js:
                above[j].append(i)
        return below, above

    def _drop_transitions(self, bands: list[_Band], height: int) -> list[_Band]:
        """Remove the thin strips a blurred or demosaiced boundary between two bands paints
        in a third colour (magenta over yellow blends through orange): a band much thinner
        than a band just above it and one just below it, of other colours, within their
        columns. They made a blurred magenta-yellow-magenta pole read as five bands."""
        def touching(a: _Band, b: _Band) -> bool:      # b just under a, other colour, columns overlapping
            overlap = min(a.x + a.w, b.x + b.w) - max(a.x, b.x)
            return a.colour != b.colour and -1 <= b.y - (a.y + a.h) <= 2 and overlap >= 0.5 * min(a.w, b.w)
        downs, ups = self._pairs(bands, touching, 2)
        drop = set()
        for t, band in enumerate(bands):
            if ups[t] and downs[t] and any(2 * band.h < min(bands[a].h, bands[b].h) for a in ups[t] for b in downs[t]):
                drop.add(t)                  # (2h < both: far poles, whose bands are all thin, keep theirs)
        for t, band in enumerate(bands):     # a sliver under a pole's end band: its blend with the floor
            if t in drop or band.y <= 0 or band.y + band.h >= height:
                continue
            if (not ups[t]) != (not downs[t]) and all(2 * band.h < bands[n].h for n in ups[t] + downs[t]):
                drop.add(t)
        return [b for k, b in enumerate(bands) if k not in drop]

    def detect(self, image_bgr: np.ndarray, camera: Camera) -> list[Detection]:
        img = check_image(image_bgr, camera)
        raw = self._bands(self.segment(img))
        out = self._chains(self._drop_transitions(raw, img.shape[0]), img, camera)
        seeds = [(b.x, b.y, b.w, b.h) for b in raw if b.w <= SMALL_BAND_PX]
        for r in self._profile.read(img, seeds, [d.box for d in out]):
            d = self._profile_pole(r, img, camera)
            if d is not None:
                out.append(d)
        out = [d for d in out if not ringing_ghost(img, d.box)]
        if self.min_width_px > 0.0:
            out = [d for d in out if self.width_px(d, camera) >= self.min_width_px]
        out.sort(key=lambda d: d.range)
        return out

    def width_px(self, d: Detection, camera: Camera) -> float:
        """[px] the pole's width in the image that its read range and bearing imply."""
        return camera.width_px(self.palette.radius, d.range, d.bearing)

    def _chains(self, bands: list[_Band], img: np.ndarray, camera: Camera) -> list[Detection]:
        """The poles of stacked bands: chains of exactly three, none branching."""
        below, above = self._pairs(bands, self._stacked, 3)
        below, above = self._nearest(bands, below)
        out = []
        for i in range(len(bands)):
            if above[i]:
                continue                            # not a chain's top
            chain, ok = [i], True
            while below[chain[-1]]:
                nxt = below[chain[-1]]
                if len(nxt) != 1 or len(above[nxt[0]]) != 1 or len(chain) > 4:
                    ok = False                      # branching or too long: ambiguous
                    break
                chain.append(nxt[0])
            if ok and len(chain) > 3:
                chain = self._trim_specks([bands[k] for k in chain], chain)
            if ok and len(chain) == 3:
                d = self._pole([bands[k] for k in chain], img, camera)
                if d is not None:
                    out.append(d)
        return out

    def _profile_pole(self, r: ProfileRead, img: np.ndarray, camera: Camera) -> Detection | None:
        """A profile read as a Detection: bearing from the chroma-weighted centre of its
        columns, range from its ends found to a sub-pixel row as for a banded pole."""
        half = 0.5 * self._profile.width(r)
        x0 = max(0, int(np.floor(r.column + 1.0 - half)) - 1)
        x1 = min(img.shape[1], int(np.ceil(r.column + 1.0 + half)) + 1)
        weight = chroma(img[r.top:r.bottom, x0:x1]).sum(axis=0)
        weight -= weight.min()
        u = x0 + 0.5 + float(weight @ np.arange(len(weight)) / weight.sum()) if weight.sum() > 0 else r.column + 1.0
        cols = slice(r.column, r.column + 2)
        (t0, th), (b0, bh) = r.runs[0], r.runs[2]
        top = _edge(img, cols, _Band(0, r.column, t0, 2, th, 2 * th, t0, t0 + th), r.top, up=True)
        bot = _edge(img, cols, _Band(0, r.column, b0, 2, bh, 2 * bh, b0, b0 + bh), r.bottom, up=False)
        (u_top, v_top), (u_bot, v_bot) = camera.undistort(u, top), camera.undistort(u, bot)
        t_top, t_bot = camera.tan_elevation(u_top, v_top), camera.tan_elevation(u_bot, v_bot)
        if t_top - t_bot <= 1e-9:
            return None
        lengths = [n for _, n in r.runs]
        w = max(2, int(round(2 * half)))
        return Detection(r.kind, r.code, camera.bearing(*camera.undistort(u, 0.5 * (top + bot))),
                         float(self.palette.pole_height / (t_top - t_bot)),
                         (int(round(u - 0.5 * w)), r.top, w, r.bottom - r.top), sum(lengths) * w,
                         0.5 * min(lengths) / max(lengths))

    @staticmethod
    def _nearest(bands: list[_Band], below: list[list[int]]) -> tuple[list[list[int]], list[list[int]]]:
        """Each band's stacking candidates cut to those nearest below it (a speck a row
        further down is not a second continuation); ties stay, and stay ambiguous."""
        def gap(i: int, j: int) -> int:
            return abs(bands[j].y - (bands[i].y + bands[i].h))
        below = [[j for j in js if gap(i, j) == min(gap(i, k) for k in js)] for i, js in enumerate(below)]
        above: list[list[int]] = [[] for _ in bands]
        for i, js in enumerate(below):
            for j in js:
                above[j].append(i)
        return below, above

    @staticmethod
    def _trim_specks(chain_bands: list[_Band], chain: list[int]) -> list[int]:
        """A chain of four or five: drop end bands that are specks beside the others (a
        JPEG block or a blurred floor of a near hue paints a few pixels of a palette colour
        against a pole's end). Returns the chain unchanged when what is left is not three."""
        while len(chain) > 3:
            ends = (0, len(chain) - 1)
            inner = sorted(b.area for b in chain_bands[1:-1])
            small = [e for e in ends if 3 * chain_bands[e].area < inner[len(inner) // 2]]
            if not small:
                return chain
            e = min(small, key=lambda e: chain_bands[e].area)
            del chain[e], chain_bands[e]
        return chain

    def _pole(self, chain: list[_Band], img: np.ndarray, camera: Camera) -> Detection | None:
        shape = img.shape
        code = tuple(self._names[b.colour] for b in chain)
        kind = self.palette.kind_of(code)           # type: ignore[arg-type]
        if kind is None:
            return None
        x0 = min(b.x for b in chain)
        x1 = max(b.x + b.w for b in chain)
        y0, y1 = chain[0].y, chain[-1].y + chain[-1].h
        if x0 <= 0 or x1 >= shape[1]:
            return None                             # cut by a side: its column (bearing) is unknown
        p = self.palette
        if 2 * max(b.w for b in chain) + 2 < (y1 - y0) * 2 * p.radius / (3 * p.band_height):
            return None                             # under half a pole's width for its height: a demosaicing fringe
        cut = y0 <= 0 or y1 >= shape[0]             # so near that an end band leaves the frame
        if cut and not self.read_cut_ends:
            return None
        # each band's span up to the midpoints of the gaps to its neighbours: a blurred or
        # JPEG-bled boundary moves into one band as much as it leaves the other
        mid01 = 0.5 * (chain[0].y + chain[0].h + chain[1].y)
        mid12 = 0.5 * (chain[1].y + chain[1].h + chain[2].y)
        hs = [mid01 - chain[0].y, mid12 - mid01, chain[2].y + chain[2].h - mid12]
        whole = [h for k, h in enumerate(hs) if not (cut and ((k == 0 and y0 <= 0) or (k == 2 and y1 >= shape[0])))]
        if max(whole) > self.max_height_ratio * min(whole) + 1 or max(hs) > self.max_height_ratio * hs[1] + 1:
            return None                             # a band partly hidden
        # horizontal extent: the widest band (occlusion narrows bands, it does not widen them)
        widest = max(chain, key=lambda b: b.w)
        u = widest.x + 0.5 * widest.w
        if cut:   # all three colours are seen; the range comes from the whole middle band
            top, bot, height = chain[1].top, chain[1].bottom, p.band_height
        else:     # the pole's ends, to a tenth of a pixel (where the colour is half the band's)
            cols = slice(int(u - 0.25 * widest.w), max(int(u - 0.25 * widest.w) + 1, int(np.ceil(u + 0.25 * widest.w))))
            top = _edge(img, cols, chain[0], y0, up=True)
            bot = _edge(img, cols, chain[2], y1, up=False)
            height = p.pole_height
        # through the lens's calibration (camera_info D) to the pinhole's pixels
        (u_top, v_top), (u_bot, v_bot) = camera.undistort(u, top), camera.undistort(u, bot)
        t_top, t_bot = camera.tan_elevation(u_top, v_top), camera.tan_elevation(u_bot, v_bot)
        if t_top - t_bot <= 1e-9:
            return None
        rng = height / (t_top - t_bot)
        fill = sum(b.area for b in chain) / sum(b.w * b.h for b in chain)
        even = min(whole) / max(whole) * (0.5 if cut else 1.0)
        return Detection(kind, code, camera.bearing(*camera.undistort(u, 0.5 * (y0 + y1))), float(rng),  # type: ignore[arg-type]
                         (x0, y0, x1 - x0, y1 - y0), sum(b.area for b in chain),
                         float(max(0.0, min(1.0, fill * even))))


def _edge(img: np.ndarray, cols: slice, band: _Band, edge: int, up: bool) -> float:
    """The sub-pixel row of a pole's top (up) or bottom end: where the mean colour of the
    centre columns is halfway between the band's and the background's beyond it (a blur
    or a JPEG block spreads an edge evenly to both sides, so the halfway point stays put).
    Falls back to the band's core edge when the background does not contrast."""
    h = img.shape[0]
    step = -1 if up else 1
    inside = band.y + band.h // 2
    beyond = edge + step * 3 if up else edge + 2
    if not (0 <= beyond < h) or not (0 <= inside < h):
        return float(edge)
    lo, hi = (beyond, inside) if up else (inside, beyond)
    prof = img[lo:hi + 1, cols].astype(np.float32).mean(axis=1)        # rows lo..hi
    c_in, c_out = prof[inside - lo], prof[beyond - lo]
    d = c_in - c_out
    dd = float(d @ d)
    if dd < 900.0:                       # < 30 grey levels apart: no edge to measure
        return float(edge)
    f = (prof - c_out) @ d / dd          # 0 = background, 1 = band, per row
    rows = range(beyond - lo, inside - lo - step, -step)   # up to the band's middle row itself
    prev = None
    for r in rows:                       # walk from the background towards the band
        if f[r] >= 0.5:
            if prev is None:
                return float(edge)
            t = (0.5 - f[prev]) / (f[r] - f[prev])
            centre = (lo + prev) + t * (r - prev) + 0.5          # pixel centres at row + 0.5
            return float(centre)
        prev = r
    return float(edge)


def detections_to_blobs(dets: list[Detection]) -> list[tuple[int, float, float, float]]:
    """(kind number, bearing, range, id) tuples for roleswitch_robot.core.percept."""
    from ..core.percept import KIND_NAMES
    return [(KIND_NAMES.index(d.kind) if d.kind in KIND_NAMES else 0, d.bearing, d.range, -1.0) for d in dets]


__all__ = ["BarcodeDetector", "Detection", "ImageError", "check_image", "detections_to_blobs"]
