"""Palette calibration for real poles: camera images of each kind's pole -> HSV boxes.

    palette_calibrate IMAGES_DIR [--out palette.yaml] [--base PALETTE] [--hfov 80] [--jpeg Q]
                      [--near-only] [--no-report]

Each image shows one pole in front of a plain background (a wall, the floor), taken by the
robot's own camera under the lighting it will run in; its kind is the file name's first
word (`ENEMY_2m.png`, `mine-left.jpg`) or the name of the folder it is in (`MINE/1.png`).
The pole is what differs from its row's median colour (a plain background is the same
along a row), tall and narrow; its three bands are its thirds, sampled away from their
edges (where colours blend). The photos' poles are also shrunk to the far widths the
camera sees (far_poles), since far away a pole is smaller, blurred, darker and mixed with
its neighbours. Each colour's box spans the samples that are still that colour, near
(0.5-99.5 %) and far (95 %), with a hue margin. Its saturation floor stays above the
background's (a white-balance shift can make a grey floor orange) and above the blends of
other colours in the photos. Two colours whose hue ranges meet are split halfway between
their hues. The report says what the photos cover, each colour's box and drift, the hue
margins, the codes whose bands blend into a third colour, and what the palette finds
across range (calibration_report). The code table and pole geometry come from the base
palette (default: the installed one).
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import cv2
import numpy as np

from ..files import atomic_path
from .calibration_report import range_lines, range_table
from .far_poles import FAR_WIDTHS, far_band_samples, lens_blur
from .palette import Colour, Palette, PaletteError, blend_conflicts, load_palette, parse_palette

IMAGE_SUFFIXES = {".png", ".jpg", ".jpeg", ".bmp", ".ppm", ".tif", ".tiff"}
HUE_MARGIN = 4          # [OpenCV H units] widening of a colour's sampled hue range
MIN_POLE_PX = 9         # [px] a pole image shorter than this gives too few samples


class CalibrationError(ValueError):
    """Bad calibration input: the message names the file and what is wrong."""


def kind_of_file(path: Path, root: Path, kinds: list[str]) -> str:
    """The kind a calibration image shows: its folder's name, else its name's first two
    words (ROBOT_ALIVE_1.png), else its first word (MINE-2m.png)."""
    rel = path.relative_to(root)
    words = path.stem.replace("-", "_").split("_")
    candidates = ([rel.parts[0]] if len(rel.parts) > 1 else []) + ["_".join(words[:2]), words[0]]
    upper = {k.upper(): k for k in kinds}
    for c in candidates:
        if c.upper() in upper:
            return upper[c.upper()]
    raise CalibrationError(f"{path}: cannot tell the pole's kind from its name; name it KIND_... or put it in a "
                           f"folder named KIND (kinds: {', '.join(kinds)})")


def find_pole(img: np.ndarray, where: str) -> tuple[int, int, int, int]:
    """(x, y, w, h) of the tall object that differs from its row's median colour."""
    bg = np.median(img, axis=1, keepdims=True)
    diff = np.abs(img.astype(np.int16) - bg.astype(np.int16)).max(axis=2)
    mask = (diff > 40).astype(np.uint8)
    mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((2, 2), np.uint8))
    # the blend of two bands at their boundary can match the background's colour (magenta
    # over green blurs to a brown floor's): a gap of a few rows does not split the pole
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((7, 1), np.uint8))
    n, _, stats, _ = cv2.connectedComponentsWithStats(mask)
    best = None
    for k in range(1, n):
        x, y, w, h, area = stats[k]
        if h >= MIN_POLE_PX and h >= 2 * w and x > 0 and x + w < img.shape[1] and (best is None or area > best[4]):
            best = (x, y, w, h, area)
    if best is None:
        raise CalibrationError(f"{where}: no pole found (a tall, narrow object at least {MIN_POLE_PX} px high in "
                               "front of a plain background)")
    return int(best[0]), int(best[1]), int(best[2]), int(best[3])


def _middle_columns(x: int, w: int) -> slice:
    """The pole's columns away from its sides (its middle 60 %, at least one)."""
    return slice(x + int(0.2 * w), x + w - int(0.2 * w) if w > 2 else x + w)


def _middle_rows(y: int, h: int, k: int) -> tuple[slice, float]:
    """Band k's rows away from its edges (its middle half), and the row of its lower edge."""
    a, b = y + k * h / 3, y + (k + 1) * h / 3
    lo, hi = int(round(a + 0.25 * (b - a))), int(round(b - 0.25 * (b - a)))
    return slice(lo, max(hi, lo + 1)), b


def band_pixels(img: np.ndarray, box: tuple[int, int, int, int]) -> list[np.ndarray]:
    """The three bands' pixels (top, middle, bottom), away from band edges and the pole's sides."""
    x, y, w, h = box
    return [img[_middle_rows(y, h, k)[0], _middle_columns(x, w)] for k in range(3)]


def fringe_pixels(img: np.ndarray, box: tuple[int, int, int, int], code: tuple[str, str, str]) -> list:
    """[(colours, pixels)]: the pixels where the lens blends the pole's colours, which must
    not read as any other colour: each band's sides (its outer column and the background's
    first, in its middle rows) and each boundary between two bands (two rows each side,
    in the pole's middle columns)."""
    x, y, w, h = box
    cols = [c for c in (x - 1, x, x + w - 1, x + w) if 0 <= c < img.shape[1]]
    out = []
    for k in range(3):
        rows, lower = _middle_rows(y, h, k)
        out.append(({code[k]}, img[rows][:, cols].reshape(-1, 3)))
        if k < 2:
            edge = int(round(lower))
            out.append(({code[k], code[k + 1]}, img[max(0, edge - 2):edge + 2, _middle_columns(x, w)].reshape(-1, 3)))
    return out


@dataclasses.dataclass
class PolePhoto:
    """One calibration photo, measured: its pole's box, the lens blur at its sides, its
    distance (from the pole's apparent height) and its background's pixels (HSV)."""
    path: Path
    kind: str
    image: np.ndarray
    box: tuple[int, int, int, int]
    blur: float
    distance: float
    background: np.ndarray


def measure_photo(path: Path, kind: str, palette: Palette, hfov: float) -> PolePhoto:
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise CalibrationError(f"{path}: not an image OpenCV can read")
    box = find_pole(img, str(path))
    x, y, w, h = box
    rest = np.ones(img.shape[:2], bool)
    rest[max(0, y - 2):y + h + 2, max(0, x - 2):x + w + 2] = False
    fy = 0.5 * img.shape[1] / np.tan(0.5 * hfov)
    return PolePhoto(path, kind, img, box, lens_blur(img, box), float(fy * palette.pole_height / h),
                     cv2.cvtColor(img, cv2.COLOR_BGR2HSV)[rest])


def _hsv(bgr: np.ndarray) -> np.ndarray:
    px = np.clip(np.asarray(bgr, np.float32).reshape(-1, 3) + 0.5, 0, 255).astype(np.uint8)
    return cv2.cvtColor(px[None], cv2.COLOR_BGR2HSV)[0].astype(float)


def unwrapped_hue(h: np.ndarray) -> tuple[np.ndarray, float]:
    """Hues (OpenCV 0-179, a circle) unwrapped around their circular mean: (hues, mean);
    a colour near red has samples on both sides of H = 0."""
    a = h * (2 * np.pi / 180.0)
    mean = float(np.mod(np.degrees(np.arctan2(np.sin(a).mean(), np.cos(a).mean())) / 2.0, 180.0))
    return mean + np.mod(h - mean + 90.0, 180.0) - 90.0, mean


@dataclasses.dataclass
class ColourFit:
    name: str
    h: list[float]              # [lo, hi] with the margin, within 0-179
    s: float                    # saturation floor
    v: float                    # value floor
    centre: float               # circular mean hue
    rgb: np.ndarray
    n: int
    s_bg: float                 # the background's saturation in this hue range
    near: np.ndarray            # median HSV up close
    far: np.ndarray | None      # median HSV at the smallest synthesised width (of the samples still the colour)
    far_kept: float             # the share of those still the colour
    clamped: float = 0.0        # share of samples beyond H 0 / 179 (red), left out
    own_s: tuple = ()           # (near, far) saturations of its samples
    fringe: float = 0.0         # share of other colours' blends (fringe_pixels) still inside the box


HUE_SLACK = 8.0           # [H units] a sample still counts as its colour this much nearer another's hue
FAR_HUE_SHARE = 0.95       # the far samples' hues a box must hold (their middle 95 %): a far band's
#                            rows blend with its neighbours, and the tails of that blend are other colours'
FAR_FLOOR_SHARE = 0.95     # ... and the share above its saturation and value floors


def _hue_distance(h: np.ndarray, centre: float) -> np.ndarray:
    return np.abs(np.mod(h - centre + 90.0, 180.0) - 90.0)


def still_the_colour(hsv: np.ndarray, centre: float, others: list[float]) -> np.ndarray:
    """The samples (HSV) that are still this colour: coloured (S >= 40) and not much nearer
    in hue to another colour's centre than to its own (HUE_SLACK). A band too small for the lens is a blend
    of its neighbours (a 4 px BLUE between ORANGE bands under a 1.5 px blur reads olive):
    no box can read it, and widening one for it would swallow the others."""
    near_own = _hue_distance(hsv[:, 0], centre)
    keep = hsv[:, 1] >= 40
    for c in others:
        keep &= near_own < _hue_distance(hsv[:, 0], c) + HUE_SLACK
    return keep


def fit_colour(name: str, near_bgr: np.ndarray, far_bgr: np.ndarray | None, bg: np.ndarray,
               smallest: np.ndarray | None, centre: float, others: list[float]) -> ColourFit:
    """One colour's box: its photos' samples that are still the colour (a photo's pole at
    5 m has bands of a few pixels, blended at their edges), their range (0.5-99.5 %)
    widened to hold most of its far samples (FAR_HUE_SHARE, FAR_FLOOR_SHARE), with a hue
    margin; its saturation floor above the background's in the same hues. `centre`: its
    hue in the nearest photo; `others`: the other colours'."""
    near = _hsv(near_bgr)
    near = near[still_the_colour(near, centre, others)]
    h = centre + np.mod(near[:, 0] - centre + 90.0, 180.0) - 90.0
    lo = np.percentile(np.column_stack([h, near[:, 1:]]), 0.5, axis=0)
    hi = np.percentile(h, 99.5)
    n, far_s = len(near), np.zeros(0)
    far = _hsv(far_bgr) if far_bgr is not None and len(far_bgr) else np.zeros((0, 3))
    far = far[still_the_colour(far, centre, others)]
    if len(far):
        fh = centre + np.mod(far[:, 0] - centre + 90.0, 180.0) - 90.0
        tail = 50.0 * (1.0 - FAR_HUE_SHARE)
        lo[0], hi = min(lo[0], np.percentile(fh, tail)), max(hi, np.percentile(fh, 100.0 - tail))
        lo[1:] = np.minimum(lo[1:], np.percentile(far[:, 1:], 100.0 * (1.0 - FAR_FLOOR_SHARE), axis=0))
        far_s = far[:, 1]
        n += len(far)
    # a box cannot cross H 0 / 179 (the palette leaves red out): what lies beyond is left out
    box = [max(0.0, lo[0] - HUE_MARGIN), min(179.0, hi + HUE_MARGIN)]
    clamped = float(np.mean((h < 0) | (h > 179))) if box != [lo[0] - HUE_MARGIN, hi + HUE_MARGIN] else 0.0
    in_hue = bg[(bg[:, 0] >= box[0]) & (bg[:, 0] <= box[1])]
    s_bg = float(np.percentile(in_hue[:, 1], 99.9)) if len(in_hue) else 0.0
    s_low = max(0.5 * lo[1], s_bg + 10.0, 40.0)
    if s_low > lo[1]:
        s_low = max(s_bg + 5.0, 0.5 * (s_bg + lo[1]))   # too close to the background: halfway
    return ColourFit(name, box, s_low, max(0.5 * lo[2], 30.0), centre,
                     np.median(near_bgr.reshape(-1, 3), axis=0)[::-1], n, s_bg,
                     np.median(near, axis=0), *_smallest(smallest, centre, others), clamped, (near[:, 1], far_s))


def _smallest(smallest: np.ndarray | None, centre: float, others: list[float]) -> tuple:
    """(median HSV, share still the colour) of the samples at the smallest far width."""
    if smallest is None or not len(smallest):
        return None, 0.0
    hsv = _hsv(smallest)
    keep = still_the_colour(hsv, centre, others)
    return (np.median(hsv[keep], axis=0) if keep.any() else None), float(keep.mean())


FRINGE_FAR_SHARE = 0.9     # a floor raised against fringes keeps at least this share of the far samples


def guard_fringes(fit: ColourFit, fringes: np.ndarray) -> None:
    """Raise a colour's saturation floor above the blends of other colours (fringe_pixels)
    that fall in its box (CYAN against an orange-cast floor blends, one pixel wide, into
    GREEN: a GREEN outline round a CYAN band breaks the band shapes), as far as it keeps 99 % of its near
    samples and FRINGE_FAR_SHARE of its far ones; what is still inside is reported."""
    if not len(fringes):
        return
    hsv = _hsv(fringes)
    inside = hsv[(hsv[:, 0] >= fit.h[0]) & (hsv[:, 0] <= fit.h[1]) & (hsv[:, 1] >= fit.s) & (hsv[:, 2] >= fit.v)]
    if not len(inside):
        return
    near_s, far_s = fit.own_s
    cap = float(np.percentile(near_s, 1.0))
    if len(far_s):
        cap = min(cap, float(np.percentile(far_s, 100.0 * (1.0 - FRINGE_FAR_SHARE))))
    fit.s = max(fit.s, min(float(inside[:, 1].max()) + 3.0, cap))
    fit.fringe = float(np.mean(inside[:, 1] >= fit.s)) * len(inside) / len(hsv)


def split_overlaps(fits: list[ColourFit]) -> list[tuple[str, str, float]]:
    """Neighbouring hue ranges that meet are split halfway between their centres; the
    margins (OpenCV H units, <= 0: they overlapped) between neighbours, in hue order."""
    order = sorted(fits, key=lambda f: f.centre)
    margins = []
    for a, b in zip(order, order[1:]):
        gap = b.h[0] - a.h[1]
        margins.append((a.name, b.name, gap))
        if gap <= 0:
            mid = np.floor(0.5 * (a.centre + b.centre))
            a.h[1], b.h[0] = mid, mid + 1
    return margins


def calibrate(images: list[tuple[Path, str]], base: Palette, hfov: float = np.radians(80.0),
              far: bool = True, check_range: bool = True, jpeg: int = 0) -> tuple[Palette, list[str]]:
    """The calibrated palette and its report. `far`: also fit the colours of the photos'
    poles shrunk to far widths (far_poles), so the boxes hold across the camera's range;
    `check_range`: the report says what the palette finds across range (calibration_report);
    `jpeg`: the quality of the compressed topic the robot's images come through (0: raw)."""
    photos = [measure_photo(p, kind, base, hfov) for p, kind in images]
    near: dict[str, list[np.ndarray]] = {c.name: [] for c in base.colours}
    farther: dict[str, list[np.ndarray]] = {c.name: [] for c in base.colours}
    smallest: dict[str, list[np.ndarray]] = {c.name: [] for c in base.colours}
    fringes: list = []
    for ph in photos:
        for colour, px in zip(base.codes[ph.kind], band_pixels(ph.image, ph.box)):
            near[colour].append(px.reshape(-1, 3).astype(np.float32))
        fringes += fringe_pixels(ph.image, ph.box, base.codes[ph.kind])
        if far:
            for width, bands in far_band_samples(ph.image, ph.box, ph.blur, jpeg=jpeg).items():
                for colour, px in zip(base.codes[ph.kind], bands):
                    farther[colour].append(px)
                    if width == FAR_WIDTHS[0]:
                        smallest[colour].append(px)
    unseen = sorted({c for code in base.codes.values() for c in code} - {n for n, v in near.items() if v})
    if unseen:
        raise CalibrationError(f"no image shows colour(s) {', '.join(unseen)}: add a pole of a kind that has them")
    bg = np.concatenate([ph.background for ph in photos]).astype(float)
    centres = {n: unwrapped_hue(_hsv(max(v, key=len))[:, 0])[1] for n, v in near.items() if v}   # the nearest pole's
    fits = [fit_colour(c.name, np.concatenate(near[c.name]),
                       np.concatenate(farther[c.name]) if farther[c.name] else None, bg,
                       np.concatenate(smallest[c.name]) if smallest[c.name] else None,
                       centres[c.name], [h for n, h in centres.items() if n != c.name])
            for c in base.colours if near[c.name]]
    margins = split_overlaps(fits)
    for fit in fits:
        guard_fringes(fit, np.concatenate([px for names, px in fringes if fit.name not in names]
                                          or [np.zeros((0, 3), np.uint8)]))
    by_name = {f.name: f for f in fits}
    weights = chroma_weights({n: np.concatenate(v) for n, v in near.items() if v})
    colours = [_colour(c, by_name.get(c.name), weights.get(c.name, 1.0)) for c in base.colours]
    pal = dataclasses.replace(base, colours=tuple(colours), source="calibrated")
    report = report_lines(pal, photos, fits, margins, far)
    if check_range:
        report += range_lines(*range_table(pal, photos, hfov))
    return pal, report


def chroma_weights(near: dict[str, np.ndarray]) -> dict[str, float]:
    """Each colour's median chroma (max - min of B, G, R) in the photos, as a share of the
    most colourful colour's: how much duller the lab's light makes it (small_poles weighs
    a band's chroma by it)."""
    median = {n: float(np.median(px.max(axis=1) - px.min(axis=1))) for n, px in near.items()}
    top = max(median.values(), default=0.0)
    return {n: float(np.clip(round(v / top, 2), 0.01, 1.0)) if top > 0 else 1.0 for n, v in median.items()}


def _colour(c: Colour, fit: ColourFit | None, chroma: float = 1.0) -> Colour:
    if fit is None:
        return c
    low = (int(max(0, np.ceil(fit.h[0]))), int(np.clip(round(fit.s), 0, 255)), int(np.clip(round(fit.v), 0, 255)))
    high = (int(min(179, np.floor(fit.h[1]))), 255, 255)
    return Colour(c.name, tuple(int(round(v)) for v in fit.rgb), low, high, chroma)


def report_lines(pal: Palette, photos: list[PolePhoto], fits: list[ColourFit], margins, far: bool) -> list[str]:
    """What the photos cover, each colour's box and drift with distance, the hue margins,
    and the codes whose bands blend into a third colour (with a code that would not)."""
    out = coverage(photos)
    for f in fits:
        c = pal.colour(f.name)
        line = (f"{c.name:<8} H {c.hsv_low[0]:>3}-{c.hsv_high[0]:<3} S >= {c.hsv_low[1]:>3} V >= {c.hsv_low[2]:>3}"
                f"   near HSV {tuple(int(v) for v in f.near)}")
        if f.far is not None:
            line += f", at {FAR_WIDTHS[0]:.0f} px wide {tuple(int(v) for v in f.far)}"
        if f.far_kept < 0.9 and far:
            line += f" ({100 * (1 - f.far_kept):.0f} % of its {FAR_WIDTHS[0]:.0f}-px samples no longer read as it)"
        line += f"; {f.n} px, background S up to {f.s_bg:.0f} in this hue"
        if c.chroma < 1.0:
            line += f"; {100 * c.chroma:.0f} % as colourful as the most colourful"
        if f.fringe:
            line += f"; {100 * f.fringe:.1f} % of other colours' blends read as {f.name}"
        if f.clamped:
            line += f"; {100 * f.clamped:.1f} % of its samples cross red (H 0/179), left out"
        out.append(line)
    if not far:
        out.append("far poles not modelled (--near-only): the boxes hold for the photos' distances only")
    out.append("hue margins between neighbouring colours (OpenCV H units; <= 0: they overlapped, split halfway):")
    out += [f"  {a} | {b}: {gap:+.0f}" for a, b, gap in margins]
    for kind, up, down, third in blend_conflicts(pal):
        out.append(f"warning: code {kind}: {up} over {down} blends into {third}" + _suggest(pal, kind))
    return out


def coverage(photos: list[PolePhoto]) -> list[str]:
    """The distances each kind's photos cover (from the poles' apparent heights), and a
    warning when they are too few for the far boxes to be trusted."""
    out = []
    for kind in sorted({p.kind for p in photos}):
        ds = sorted(p.distance for p in photos if p.kind == kind)
        out.append(f"{kind}: {len(ds)} photo(s) at {', '.join(f'{d:.1f}' for d in ds)} m")
        if len(ds) < 2:
            out.append(f"warning: {kind}: one photo only; take 2-3 at different distances (1-5 m)")
        elif max(ds) < 3.0:
            out.append(f"warning: {kind}: all photos within {max(ds):.1f} m; add one at 3-5 m (far poles are "
                       "synthesised from them, better from a farther one)")
    blurs = [p.blur for p in photos]
    out.append(f"lens blur measured at the poles' sides: {np.median(blurs):.2f} px (sigma, median of {len(blurs)})")
    return out


def _suggest(pal: Palette, kind: str) -> str:
    """'; try [A, B, A]' with the first code of other colours that is free and blends into
    no third colour, or '' when none is."""
    used = set(pal.codes.values())
    names = [c.name for c in pal.colours]
    for top in names:
        for mid in names:
            code = (top, mid, top)
            if mid == top or code in used:
                continue
            trial = dataclasses.replace(pal, codes=dict(pal.codes, **{kind: code}))
            if not any(k == kind for k, *_ in blend_conflicts(trial)):
                return f"; a code that would not: [{top}, {mid}, {top}]"
    return ""


def palette_yaml(pal: Palette, note: str) -> str:
    lines = [f"# {note}", "colors:"]
    for c in pal.colours:
        chroma = f", chroma: {c.chroma:g}" if c.chroma < 1.0 else ""
        lines.append(f"  {c.name}: {{rgb: {list(c.rgb)}, hsv_low: {list(c.hsv_low)}, hsv_high: {list(c.hsv_high)}"
                     f"{chroma}}}")
    lines.append("codes:")
    lines += [f"  {k}: [{', '.join(v)}]" for k, v in pal.codes.items()]
    lines += ["pole:", f"  band_height: {pal.band_height}", f"  radius: {pal.radius}", f"  base_height: {pal.base_height}"]
    return "\n".join(lines) + "\n"


def collect(root: Path, kinds: list[str]) -> list[tuple[Path, str]]:
    if not root.is_dir():
        raise CalibrationError(f"{root}: not a folder of images")
    files = sorted(p for p in root.rglob("*") if p.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise CalibrationError(f"{root}: no images ({', '.join(sorted(IMAGE_SUFFIXES))})")
    return [(p, kind_of_file(p, root, kinds)) for p in files]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="palette_calibrate", description=__doc__.split("\n\n")[0])
    ap.add_argument("images", type=Path, help="folder of pole images (KIND_*.png or KIND/*.png)")
    ap.add_argument("--out", type=Path, default=Path("palette.yaml"), help="palette YAML to write (default palette.yaml)")
    ap.add_argument("--base", default=None, help="palette whose codes and pole geometry to keep (default: installed)")
    ap.add_argument("--hfov", type=float, default=80.0, help="the camera's horizontal field of view [deg] (default 80)")
    ap.add_argument("--near-only", action="store_true", help="fit the photos' own colours only, no far poles")
    ap.add_argument("--jpeg", type=int, default=None,
                    help="the quality of the compressed image topic the robot will see (default: 60 when the photos "
                         "are JPEG files, else none: raw images)")
    ap.add_argument("--no-report", action="store_true", help="skip the check across range (a few seconds)")
    a = ap.parse_args(argv)
    if a.jpeg is not None and not 0 <= a.jpeg <= 100:
        print(f"palette_calibrate: --jpeg {a.jpeg}: expected a quality 1-100 (0: raw)", file=sys.stderr)
        return 2
    if not 10.0 <= a.hfov <= 170.0:
        print(f"palette_calibrate: --hfov {a.hfov}: expected 10-170 degrees", file=sys.stderr)
        return 2
    try:
        base = load_palette(a.base, warn=False)
        images = collect(a.images, list(base.codes))
        jpeg = a.jpeg if a.jpeg is not None else (60 if any(p.suffix.lower() in (".jpg", ".jpeg") for p, _ in images) else 0)
        pal, report = calibrate(images, base, np.radians(a.hfov), far=not a.near_only, jpeg=jpeg,
                                check_range=not a.no_report)
        text = palette_yaml(pal, f"calibrated by palette_calibrate from {len(images)} images in {a.images}")
        parse_palette(__import__("yaml").safe_load(text), str(a.out))       # it must load back
    except (CalibrationError, PaletteError) as e:
        print(f"palette_calibrate: {e}", file=sys.stderr)
        return 2
    print(f"{len(images)} images, {len(base.codes)} kinds")
    print("\n".join(report))
    a.out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(a.out) as tmp:
        tmp.write_text(text)
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
