"""Palette calibration for real poles: camera images of each kind's pole -> HSV boxes.

    palette_calibrate IMAGES_DIR [--out palette.yaml] [--base PALETTE]

Each image shows one pole in front of a plain background (a wall, the floor), taken by the
robot's own camera under the lighting it will run in; its kind is the file name's first
word (`ENEMY_2m.png`, `mine-left.jpg`) or the name of the folder it is in (`MINE/1.png`).
The pole is what differs from its row's median colour (a plain background is the same
along a row), tall and narrow; its three bands are its thirds, sampled away from their
edges (where colours blend). Each colour's box spans its samples (0.5-99.5 %) with a
margin, its saturation floor stays above the background's (a white-balance shift can make
a grey floor orange), and two colours whose hue ranges meet are split halfway between
their medians. The margins between neighbouring hues are reported; the code table and
pole geometry come from the base palette (default: the installed one).
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import cv2
import numpy as np

from ..files import atomic_path
from .palette import Colour, Palette, PaletteError, blend_conflicts, load_palette, parse_palette

IMAGE_SUFFIXES = {".png", ".jpg", ".jpeg", ".bmp", ".ppm", ".tif", ".tiff"}
HUE_MARGIN = 4          # [OpenCV H units] widening of a colour's sampled hue range
MIN_POLE_PX = 9         # [px] a pole image shorter than this gives too few samples


class CalibrationError(ValueError):
    """Bad calibration input: the message names the file and what is wrong."""


@dataclasses.dataclass
class Samples:
    hsv: list[np.ndarray] = dataclasses.field(default_factory=list)
    bgr: list[np.ndarray] = dataclasses.field(default_factory=list)

    def add(self, bgr: np.ndarray) -> None:
        self.bgr.append(bgr.reshape(-1, 3))
        self.hsv.append(cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV).reshape(-1, 3))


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


def band_pixels(img: np.ndarray, box: tuple[int, int, int, int]) -> list[np.ndarray]:
    """The three bands' pixels (top, middle, bottom), away from band edges and the pole's sides."""
    x, y, w, h = box
    xs = slice(x + max(0, int(0.2 * w)), x + w - max(0, int(0.2 * w)) if w > 2 else x + w)
    out = []
    for k in range(3):
        a, b = y + k * h / 3, y + (k + 1) * h / 3
        lo, hi = int(round(a + 0.25 * (b - a))), int(round(b - 0.25 * (b - a)))
        out.append(img[lo:max(hi, lo + 1), xs])
    return out


def calibrate(images: list[tuple[Path, str]], base: Palette) -> tuple[Palette, list[str]]:
    """The calibrated palette and a report (one line per colour, then the hue margins)."""
    samples = {c.name: Samples() for c in base.colours}
    background = []
    for path, kind in images:
        img = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if img is None:
            raise CalibrationError(f"{path}: not an image OpenCV can read")
        box = find_pole(img, str(path))
        for colour, px in zip(base.codes[kind], band_pixels(img, box)):
            samples[colour].add(px)
        x, y, w, h = box
        rest = np.ones(img.shape[:2], bool)
        rest[max(0, y - 2):y + h + 2, max(0, x - 2):x + w + 2] = False
        background.append(cv2.cvtColor(img, cv2.COLOR_BGR2HSV)[rest])
    bg = np.concatenate(background)
    used = [c for c in base.colours if samples[c.name].hsv]
    unseen = sorted({c for code in base.codes.values() for c in code} - {c.name for c in used})
    if unseen:
        raise CalibrationError(f"no image shows colour(s) {', '.join(unseen)}: add a pole of a kind that has them")
    stats = {}
    for c in used:
        hsv = np.concatenate(samples[c.name].hsv).astype(float)
        h = hsv[:, 0]
        if h.max() - h.min() > 90:        # the samples wrap around red (H 0 / 179): refused, say so
            raise CalibrationError(f"colour {c.name}: hue samples wrap around H = 0 (red): not supported")
        lo = np.percentile(hsv, 0.5, axis=0)
        hi = np.percentile(hsv, 99.5, axis=0)
        med = np.median(hsv, axis=0)
        in_hue = bg[(bg[:, 0] >= lo[0] - HUE_MARGIN) & (bg[:, 0] <= hi[0] + HUE_MARGIN)]
        s_bg = float(np.percentile(in_hue[:, 1], 99.9)) if len(in_hue) else 0.0
        s_low = max(0.5 * lo[1], s_bg + 10.0, 40.0)
        if s_low > lo[1]:
            s_low = max(s_bg + 5.0, 0.5 * (s_bg + lo[1]))   # too close to the background: halfway
        stats[c.name] = {"h": [lo[0] - HUE_MARGIN, hi[0] + HUE_MARGIN], "s": s_low, "v": max(0.5 * lo[2], 30.0),
                         "med": med, "rgb": np.median(np.concatenate(samples[c.name].bgr), axis=0)[::-1],
                         "n": len(hsv), "s_bg": s_bg}
    order = sorted(stats, key=lambda n: stats[n]["med"][0])
    margins = []
    for a, b in zip(order, order[1:]):       # split overlapping hue ranges between the medians
        gap = stats[b]["h"][0] - stats[a]["h"][1]
        margins.append((a, b, gap))
        if gap <= 0:
            mid = 0.5 * (stats[a]["med"][0] + stats[b]["med"][0])
            stats[a]["h"][1], stats[b]["h"][0] = np.floor(mid), np.floor(mid) + 1
    colours = []
    for c in base.colours:
        if c.name not in stats:
            colours.append(c)
            continue
        st = stats[c.name]
        low = (int(max(0, np.ceil(st["h"][0]))), int(np.clip(round(st["s"]), 0, 255)), int(np.clip(round(st["v"]), 0, 255)))
        high = (int(min(179, np.floor(st["h"][1]))), 255, 255)
        colours.append(Colour(c.name, tuple(int(round(v)) for v in st["rgb"]), low, high))
    pal = dataclasses.replace(base, colours=tuple(colours), source="calibrated")
    report = [f"{c.name:<8} H {c.hsv_low[0]:>3}-{c.hsv_high[0]:<3} S >= {c.hsv_low[1]:>3} V >= {c.hsv_low[2]:>3}"
              f"   median HSV {tuple(int(v) for v in stats[c.name]['med'])}, {stats[c.name]['n']} px, "
              f"background S up to {stats[c.name]['s_bg']:.0f} in this hue" for c in colours if c.name in stats]
    report.append("hue margins between neighbouring colours (OpenCV H units; <= 0: they overlapped, split halfway):")
    report += [f"  {a} | {b}: {gap:+.0f}" for a, b, gap in margins]
    for kind, up, down, third in blend_conflicts(pal):
        report.append(f"warning: code {kind}: {up} over {down} blends into {third}")
    return pal, report


def palette_yaml(pal: Palette, note: str) -> str:
    lines = [f"# {note}", "colors:"]
    for c in pal.colours:
        lines.append(f"  {c.name}: {{rgb: {list(c.rgb)}, hsv_low: {list(c.hsv_low)}, hsv_high: {list(c.hsv_high)}}}")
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
    a = ap.parse_args(argv)
    try:
        base = load_palette(a.base, warn=False)
        images = collect(a.images, list(base.codes))
        pal, report = calibrate(images, base)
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
