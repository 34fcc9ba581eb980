"""Poles too small for band shapes: read from the colour profile down their column.

A far pole is 4-8 px wide. A Bayer mosaic or a JPEG's halved chroma then leaves each band
a speck of 2x2 to 4x4 pixels, shifted a pixel sideways and desaturated, so the band-shape
tests of the detector (stacking, widths, heights) fail although the colours are there.
Here the image is read one dimension down: the mean colour of two columns through the pole,
row by row, is classified with the palette's boxes, and three runs of a code's colours
stacked with gaps of at most MAX_GAP rows are a pole. A row much more colourful than the
background beside it is classified with a lower saturation floor (JPEG desaturates a
small pole's bands; the background beside it is not). Each of the three runs must be at
least MIN_BAND_CHROMA as colourful as the strongest: JPEG ringing paints a faint copy of a
pole's bands in the complementary colours just below and beside it, and the palette's
codes come in complementary pairs (MAGENTA-GREEN-MAGENTA and GREEN-MAGENTA-GREEN), so a
read that takes a faint band for a pole's end is a wrong code. Each band's chroma is
weighed by its colour's `chroma` in the palette (1 unless palette_calibrate measured a
colour duller in the lab's light, never below MIN_CHROMA_WEIGHT): under a strong warm
cast BLUE is a third as colourful as YELLOW on every pole, not a faint copy. Overlapping reads keep the
one whose weakest band is strongest.
"""
from __future__ import annotations

import dataclasses
import math

import cv2
import numpy as np

from .palette import Palette

SMALL_BAND_PX = 9          # [px] bands at most this wide seed a profile read (a pole >= ~5 m away)
MIN_HEIGHT = 9             # [rows] the smallest pole read so (3 px wide): under it a code is a few specks
MAX_GAP = 3                # [rows] unclassified rows allowed between two bands (a blurred boundary)
MAX_MIDDLE = 8             # [rows] the widest unclassified gap between two end bands read for a middle band
MIDDLE_CONTRAST = 15.0     # such a middle row's chroma over the background's beside it (JPEG ringing has less)
MIN_BAND_CHROMA = 0.35     # each band's peak chroma, as a share of the read's strongest band's
MIN_CHROMA_WEIGHT = 0.5    # a colour's palette chroma counts for at least this (ringing stays refused)
RELAXED_SATURATION = 0.6   # a vivid row's saturation floor, as a share of its colour's
VIVID = (2.0, 20.0)        # a row is vivid when its chroma >= 2 x the background's beside it + 20


@dataclasses.dataclass(frozen=True)
class ProfileRead:
    kind: str
    code: tuple[str, str, str]
    column: int          # the first of the two columns read
    top: int             # [row] first row of the top band
    bottom: int          # [row] one past the last row of the bottom band
    runs: tuple[tuple[int, int], ...]   # (first row, rows) of the three bands
    score: float         # the weakest band's peak chroma


def channel_luts(palette: Palette, saturation_scale: float = 1.0) -> list[np.ndarray]:
    """Per HSV channel a 256-entry table of colour bits (bit k = palette colour k); the
    saturation floors scaled by `saturation_scale`."""
    lut = [np.zeros((1, 256), np.uint8) for _ in range(3)]
    for bit, c in enumerate(palette.colours):
        for ch in range(3):
            low = int(c.hsv_low[ch] * saturation_scale) if ch == 1 else c.hsv_low[ch]
            lut[ch][0, low:c.hsv_high[ch] + 1] |= np.uint8(1 << bit)
    return lut


def blend_hues(palette: Palette, steps: int = 49) -> dict[tuple[int, int], int]:
    """(i, j) -> the colour bits whose hue range the linear mix of colours i and j passes
    through (a JPEG's shared chroma paints it, saturated, where they meet: ORANGE and BLUE
    through MAGENTA)."""
    t = np.linspace(0.02, 0.98, steps)[:, None]
    out = {}
    for i, a in enumerate(palette.colours):
        for j, b in enumerate(palette.colours):
            mix = (1 - t) * np.array(a.rgb, float) + t * np.array(b.rgb, float)
            hsv = cv2.cvtColor(np.clip(mix[None, :, ::-1] + 0.5, 0, 255).astype(np.uint8), cv2.COLOR_BGR2HSV)[0]
            coloured = hsv[:, 1] >= 30
            out[i, j] = sum(1 << k for k, c in enumerate(palette.colours) if k not in (i, j) and
                            np.any(coloured & (hsv[:, 0] >= c.hsv_low[0]) & (hsv[:, 0] <= c.hsv_high[0])))
    return out


def _labels(pixels: np.ndarray, lut: list[np.ndarray]) -> np.ndarray:
    """The palette colour index of each pixel of a 1 x n BGR row (-1: none; the lowest bit wins)."""
    h, s, v = cv2.split(cv2.cvtColor(pixels, cv2.COLOR_BGR2HSV))
    bits = cv2.bitwise_and(cv2.bitwise_and(cv2.LUT(h, lut[0]), cv2.LUT(s, lut[1])), cv2.LUT(v, lut[2]))[0]
    return _LOWEST_BIT[bits]


# the index of each byte's lowest set bit (-1 for 0)
_LOWEST_BIT = np.array([-1] + [(b & -b).bit_length() - 1 for b in range(1, 256)], np.int32)


def _runs(labels: np.ndarray) -> list[tuple[int, int, int]]:
    """(colour, first row, rows) of each run of one palette colour."""
    out, start = [], 0
    for r in range(1, len(labels) + 1):
        if r == len(labels) or labels[r] != labels[start]:
            if labels[start] >= 0:
                out.append((int(labels[start]), start, r - start))
            start = r
    return out


def band_rows(a: tuple[int, int, int], b: tuple[int, int, int], d: tuple[int, int, int]) -> tuple[float, float, float]:
    """[rows] each of three stacked runs (colour, first row, rows), counted up to the middle
    of the unclassified rows between it and its neighbour: on a 4-5 px pole the blur gives
    each boundary's rows to neither band, and a dark middle band between bright ones
    (BLUE between YELLOW) loses one to each side."""
    gap_ab = b[1] - (a[1] + a[2])
    gap_bd = d[1] - (b[1] + b[2])
    return a[2] + 0.5 * gap_ab, b[2] + 0.5 * (gap_ab + gap_bd), d[2] + 0.5 * gap_bd


def chroma(img: np.ndarray) -> np.ndarray:
    """max - min over the three channels of a BGR uint8 image, per pixel (float32)."""
    b, g, r = cv2.split(np.ascontiguousarray(img))
    return cv2.subtract(cv2.max(cv2.max(b, g), r), cv2.min(cv2.min(b, g), r)).astype(np.float32)


class ProfileReader:
    def __init__(self, palette: Palette) -> None:
        self.palette = palette
        self.names = [c.name for c in palette.colours]
        self._strict = channel_luts(palette)
        self._relaxed = channel_luts(palette, RELAXED_SATURATION)
        self._blends = blend_hues(palette)
        self._weight = [max(MIN_CHROMA_WEIGHT, c.chroma) for c in palette.colours]
        index = {n: k for k, n in enumerate(self.names)}
        # each code's ends share a colour, and no two codes share an end colour: between two
        # runs of an end colour only that code's middle colour can stand
        self._middle = {index[a]: index[b] for a, b, d in palette.codes.values() if a == d}

    def labels(self, img: np.ndarray, column: int, y0: int, y1: int) -> tuple[np.ndarray, np.ndarray]:
        """(colour index per row, the profile's chroma per row) of columns column, column + 1.
        Unclassified rows between two runs of a code's end colour take the code's middle
        colour where they are of it under the lower saturation floor: on a 4-5 px pole a dark
        middle band between bright ones (BLUE between YELLOW) is greyed by both neighbours'
        blur, not only desaturated as a vivid row is."""
        prof = (img[y0:y1, column].astype(np.float32) + img[y0:y1, column + 1]) * 0.5    # the two columns' mean
        pixels = np.clip(prof + 0.5, 0, 255).astype(np.uint8)[None]
        lab = _labels(pixels, self._strict)
        c = prof.max(axis=1) - prof.min(axis=1)
        w = img.shape[1]
        sides = np.concatenate([img[y0:y1, max(0, column - 8):max(0, column - 4)],
                                img[y0:y1, min(w, column + 6):min(w, column + 10)]], axis=1)
        if sides.shape[1]:
            background = np.median(chroma(sides), axis=1)
            vivid = c >= VIVID[0] * background + VIVID[1]
            relaxed = _labels(pixels, self._relaxed)
            lab = np.where((lab < 0) & vivid, relaxed, lab)
            lab = self._middles(lab, np.where(c >= background + MIDDLE_CONTRAST, relaxed, -1))
        return lab, c

    def _middles(self, lab: np.ndarray, relaxed: np.ndarray) -> np.ndarray:
        """lab with each gap of unclassified rows between two runs of one end colour (at
        most MAX_MIDDLE rows) given that code's middle colour where `relaxed` reads it
        (rows MIDDLE_CONTRAST more colourful than the background beside them)."""
        out = lab.copy()
        runs = _runs(lab)
        for (x, s0, n0), (y, s1, _) in zip(runs, runs[1:]):
            gap = slice(s0 + n0, s1)
            if x == y and x in self._middle and 0 < s1 - (s0 + n0) <= MAX_MIDDLE and np.all(lab[gap] < 0):
                mid = self._middle[x]
                out[gap] = np.where(relaxed[gap] == mid, mid, -1)
        return out

    def read_column(self, labelled: tuple[np.ndarray, np.ndarray], column: int, y0: int, y1: int) -> list[ProfileRead]:
        """Every code read down columns column, column + 1 between rows y0 and y1, from
        `labelled` = labels(img, column, 0, height) (every step of labels is row by row, so
        rows y0..y1 of it are the labels of that window)."""
        lab, c = labelled[0][y0:y1], labelled[1][y0:y1]
        runs = _runs(lab)
        peak = [float(c[s:s + n].max()) for _, s, n in runs]
        out = []
        for i, a in enumerate(runs):
            for j in range(i + 1, len(runs)):
                b = runs[j]
                if b[1] - (a[1] + a[2]) > MAX_GAP:
                    break                       # runs go down the column: every later one is farther
                if not self._bridged(a, b, runs[i + 1:j]):
                    continue
                for k in range(j + 1, len(runs)):
                    d = runs[k]
                    if d[1] - (b[1] + b[2]) > MAX_GAP:
                        break
                    if not self._bridged(b, d, runs[j + 1:k]):
                        continue
                    r = self._pole_read(a, b, d, (peak[i], peak[j], peak[k]), column, y0)
                    if r is not None:
                        out.append(r)
        return out

    def _bridged(self, x: tuple[int, int, int], y: tuple[int, int, int], between: list) -> bool:
        """Between two bands only 1-row strips, or strips of their blend's colours (MAX_GAP)."""
        blend = self._blends[x[0], y[0]]
        return all(n <= (MAX_GAP if blend >> col & 1 else 1) for col, _, n in between)

    def _pole_read(self, a, b, d, pk: tuple[float, float, float], column: int, y0: int) -> ProfileRead | None:
        """Three runs as a pole of the palette's codes, or None."""
        code = (self.names[a[0]], self.names[b[0]], self.names[d[0]])
        kind = self.palette.kind_of(code)
        if kind is None:
            return None
        span = d[1] + d[2] - a[1]
        if span < MIN_HEIGHT or 7.5 * min(band_rows(a, b, d)) < span:
            return None                         # a band under 40 % of a third of the pole
        weighed = tuple(v / self._weight[r[0]] for v, r in zip(pk, (a, b, d)))
        if min(weighed) < MIN_BAND_CHROMA * max(weighed):
            return None
        return ProfileRead(kind, code, column, y0 + a[1], y0 + d[1] + d[2],
                           tuple((y0 + r[1], r[2]) for r in (a, b, d)), min(pk))

    def width(self, read: ProfileRead) -> float:
        """[px] the pole's width in the image, from its height."""
        return (read.bottom - read.top) * 2 * self.palette.radius / self.palette.pole_height

    def read(self, img: np.ndarray, seeds: list[tuple[int, int, int, int]],
             taken: list[tuple[int, int, int, int]]) -> list[ProfileRead]:
        """The small poles read at the seeds (x, y, w, h of small bands) outside the boxes
        `taken`, the strongest of overlapping reads kept, none cut by the frame."""
        h, w = img.shape[:2]
        reads: list[ProfileRead] = []
        seen: list[tuple[float, int]] = []
        done: set[tuple[int, int, int]] = set()     # columns read already: a second read adds the same
        labelled: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        for x, y, bw, bh in seeds:
            u = x + 0.5 * bw
            if any(tx - 1 <= u <= tx + tw + 1 and ty - 1 <= y <= ty + th + 1 for tx, ty, tw, th in taken) or \
                    any(abs(u - su) < 2 and abs(y - sy) < 12 for su, sy in seen):
                continue
            seen.append((u, y))
            reach = 4 * max(4, bh)              # a band is a third of the pole: look 4 bands up and down
            y0, y1 = max(0, y - reach), min(h, y + bh + reach)
            base = math.floor(u - 1.0)
            for col in (base - 1, base, base + 1):
                if 1 <= col and col + 2 < w - 1 and (col, y0, y1) not in done:
                    done.add((col, y0, y1))
                    if col not in labelled:
                        labelled[col] = self.labels(img, col, 0, h)
                    reads += self.read_column(labelled[col], col, y0, y1)
        kept: list[ProfileRead] = []
        boxes = list(taken)
        for r in sorted(reads, key=lambda r: -r.score):
            if r.top <= 0 or r.bottom >= h:
                continue
            half = 0.5 * self.width(r)
            x0, x1 = r.column + 1.0 - half, r.column + 1.0 + half
            if 2 * half > SMALL_BAND_PX + 1 or x0 <= 0 or x1 >= w:
                continue                        # not small (the band shapes judge it), or cut by a side
            if painted_width(img, r.top, r.bottom, int(x0) - 2, int(math.ceil(x1)) + 2) < half:
                continue                        # under half a pole's width for its height: a fringe
            if any(bx < x1 + 1 and x0 - 1 < bx + bw and by < r.bottom and r.top < by + bh for bx, by, bw, bh in boxes):
                continue
            kept.append(r)
            boxes.append((int(math.floor(x0)), r.top, max(2, int(math.ceil(x1 - x0))), r.bottom - r.top))
        return kept


def painted_width(img: np.ndarray, top: int, bottom: int, x0: int, x1: int) -> int:
    """[px] the columns around the most colourful one, between x0 and x1, whose mean chroma
    over rows top..bottom is at least half of its."""
    c = chroma(img[top:bottom, max(0, x0):x1]).mean(axis=0)
    if c.size == 0:
        return 0
    peak = int(np.argmax(c))
    strong = c >= 0.5 * c[peak]
    lo = hi = peak
    while lo > 0 and strong[lo - 1]:
        lo -= 1
    while hi + 1 < len(c) and strong[hi + 1]:
        hi += 1
    return hi - lo + 1


def ringing_ghost(img: np.ndarray, box: tuple[int, int, int, int], ratio: float = 0.5) -> bool:
    """A read whose most colourful spot (2x2 mean chroma) is under `ratio` of the most
    colourful one near it (a pole width or more to each side, its own height above and
    below): the faint copy of a pole that JPEG ringing paints beside or below it."""
    x, y, w, h = box
    m = max(8, 2 * w, h)
    hx, hy = max(0, x - m), max(0, y - h)
    hood = cv2.blur(chroma(img[hy:y + 2 * h, hx:x + w + m]), (2, 2))
    c0, c1 = x + w // 4 - hx, max(x + w // 4 + 1, x + w - w // 4) - hx
    strength = float(hood[max(0, y - hy):y - hy + h, max(0, c0):max(0, c1)].max(initial=0.0))
    return strength < ratio * float(hood.max(initial=0.0))


__all__ = ["MAX_GAP", "MIN_BAND_CHROMA", "MIN_CHROMA_WEIGHT", "MIN_HEIGHT", "ProfileRead", "ProfileReader", "SMALL_BAND_PX", "channel_luts", "chroma",
           "painted_width", "ringing_ghost"]
