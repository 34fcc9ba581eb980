"""The palette calibration in a new lab's light: per colour cast, the shipped palette, one
calibrated from the near photos' colours only (--near-only) and one calibrated across
range (the default), each on the same scenes, by distance band.

    rs_run roleswitch_sim tools vision_casts [--scenes 300] [--photos 1.5,2.5,4] [--jpeg Q] [--bayer]
                                             [--write-doc FILE]

Photos and scenes come from the shaded-cylinder painter (measure.painted), not from the
project's renderer: three photos per kind at the --photos distances, plain background;
then --scenes scenes of 1-3 poles at 1-8 m (the 320 x 240, 80 degree camera). A pole is
found when a detection of its kind lies within 2 degrees of it; every other detection is
a false decode. The goal: where the shipped palette finds under 95 %, the calibrated one
finds at least 99 % with no false decode.
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import cv2
import numpy as np

from roleswitch_robot.files import atomic_path
from roleswitch_robot.vision import BarcodeDetector, Camera, load_palette
from roleswitch_robot.vision.calibrate import calibrate, collect

from ...experiments.protocol.stats import wilson
from .painted import CASTS, Lens, pole_photo, pole_scene

BANDS = ((1, 2), (2, 4), (4, 6), (6, 8))
PALETTES = ("shipped", "near only", "calibrated")
GOAL, SHIPPED_BELOW = 0.99, 0.95
MATCH = math.radians(2.0)


def calibrated_palettes(cast: str, photos: tuple[float, ...], seed: int, lens: Lens = Lens()) -> dict:
    """{name: palette} for the shipped palette and both calibrations from the same photos."""
    base, camera = load_palette(), Camera()
    rng = np.random.default_rng(seed)
    with tempfile.TemporaryDirectory() as d:
        for kind in base.codes:
            for x in photos:
                cv2.imwrite(str(Path(d) / f"{kind}_{x:g}m.png"), pole_photo(base, kind, x, camera, cast, rng, lens))
        images = collect(Path(d), list(base.codes))
        near, _ = calibrate(images, base, far=False, check_range=False)
        far, _ = calibrate(images, base, check_range=False, jpeg=lens.jpeg)
    return {"shipped": base, "near only": near, "calibrated": far}


def cast_row(cast: str, scenes: int, photos: tuple[float, ...], seed: int, lens: Lens = Lens()) -> dict:
    """{palette: {"bands": {band: [found, n]}, "false": n}} on one cast's scenes."""
    cv2.setNumThreads(1)
    palettes = calibrated_palettes(cast, photos, seed, lens)
    detectors = {n: BarcodeDetector(p, read_cut_ends=True) for n, p in palettes.items()}
    camera, base = Camera(), palettes["shipped"]
    out = {n: {"bands": {b: [0, 0] for b in BANDS}, "false": 0} for n in palettes}
    rng = np.random.default_rng(seed + 1000)
    for _ in range(scenes):
        img, poles = pole_scene(base, camera, cast, rng, lens=lens)
        for name, det in detectors.items():
            dets = det.detect(img, camera)
            for kind, bearing, d in poles:
                cell = out[name]["bands"][next(b for b in BANDS if b[0] <= d < b[1] or d == b[1])]
                cell[0] += any(x.kind == kind and abs(x.bearing - bearing) < MATCH for x in dets)
                cell[1] += 1
            out[name]["false"] += sum(1 for x in dets if not any(
                x.kind == k and abs(x.bearing - b) < MATCH for k, b, _ in poles))
    return out


def rate(row: dict) -> tuple[int, int]:
    return tuple(sum(v[i] for v in row["bands"].values()) for i in (0, 1))


def met(results: dict) -> bool:
    """Where the shipped palette finds under 95 %, the calibrated one finds >= 99 %, 0 false."""
    for row in results.values():
        f, n = rate(row["shipped"])
        cf, cn = rate(row["calibrated"])
        if f < SHIPPED_BELOW * n and (cf < GOAL * cn or row["calibrated"]["false"]):
            return False
    return True


def table(results: dict, scenes: int, photos: tuple[float, ...], seed: int, lens: Lens = Lens()) -> str:
    extra = (f" --jpeg {lens.jpeg}" if lens.jpeg else "") + (" --bayer" if lens.bayer else "")
    lines = [f"`tools vision_casts --scenes {scenes} --photos {','.join(f'{p:g}' for p in photos)} --seed {seed}{extra}`: "
             "found (its 95 % Wilson lower bound) by distance band, f = false decodes.", "",
             "| cast (R, G, B gains; exposure) | palette | " + " | ".join(f"{a}-{b} m" for a, b in BANDS)
             + " | all | false |", "|---|---|" + "---|" * (len(BANDS) + 2)]
    for cast, row in results.items():
        gains, exposure = CASTS[cast]
        for name in PALETTES:
            cells = [f"{f / n:.1%}" if n else "n/a" for f, n in row[name]["bands"].values()]
            f, n = rate(row[name])
            label = f"{cast} ({', '.join(f'{g:g}' for g in gains)}; {exposure:g})" if name == "shipped" else ""
            lines.append(f"| {label} | {name} | " + " | ".join(cells)
                         + f" | {f / n:.1%} (≥ {wilson(f, n)[0]:.1%}) | {row[name]['false']} |")
    lines += ["", f"Goal (where the shipped palette finds under {SHIPPED_BELOW:.0%}, the calibrated one "
              f"finds ≥ {GOAL:.0%} with no false decode): {'met' if met(results) else 'NOT met'}."]
    return "\n".join(lines)


def write_doc(path: Path, text: str, section: str) -> None:
    """Replace what lies between <!-- SECTION:begin --> and <!-- SECTION:end --> in `path`."""
    begin, end = f"<!-- {section}:begin -->", f"<!-- {section}:end -->"
    doc = path.read_text()
    if begin not in doc or end not in doc:
        raise ValueError(f"{path}: no {begin} ... {end} section to replace")
    head, rest = doc.split(begin, 1)
    with atomic_path(path) as tmp:
        tmp.write_text(head + begin + "\n" + text + "\n" + end + rest.split(end, 1)[1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="tools vision_casts", description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", type=int, default=300, help="scenes per cast (default 300)")
    ap.add_argument("--photos", default="1.5,2.5,4", help="the calibration photos' distances [m], comma-separated")
    ap.add_argument("--casts", default=",".join(CASTS), help=f"comma-separated, of {', '.join(CASTS)}")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--jpeg", type=int, default=0, help="photos and scenes through a JPEG of this quality (0: raw)")
    ap.add_argument("--bayer", action="store_true", help="photos and scenes through an RGGB mosaic, demosaiced")
    ap.add_argument("--write-doc", type=Path, default=None, help="replace the palette_casts section of this file (palette_casts_jpeg with --jpeg, ..._bayer)")
    a = ap.parse_args(argv)
    try:
        photos = tuple(float(p) for p in a.photos.split(","))
    except ValueError:
        ap.error(f"--photos: expected distances in metres separated by commas, got {a.photos!r}")
    if not all(0.8 <= p <= 8.0 for p in photos):
        ap.error(f"--photos: each in [0.8, 8] m, got {a.photos!r}")
    casts = a.casts.split(",")
    unknown = [c for c in casts if c not in CASTS]
    if unknown:
        ap.error(f"--casts: unknown {', '.join(unknown)}; expected some of {', '.join(CASTS)}")
    if a.scenes < 1 or a.workers < 1:
        ap.error("--scenes and --workers: expected >= 1")
    if not 0 <= a.jpeg <= 100:
        ap.error(f"--jpeg: expected a quality 1-100 (0: raw), got {a.jpeg}")
    lens = Lens(jpeg=a.jpeg, bayer=a.bayer)
    if a.workers > 1:
        import concurrent.futures as cf
        import multiprocessing as mp
        with cf.ProcessPoolExecutor(a.workers, mp_context=mp.get_context("spawn")) as pool:
            rows = list(pool.map(cast_row, casts, [a.scenes] * len(casts), [photos] * len(casts),
                                 [a.seed] * len(casts), [lens] * len(casts)))
    else:
        rows = [cast_row(c, a.scenes, photos, a.seed, lens) for c in casts]
    text = table(dict(zip(casts, rows)), a.scenes, photos, a.seed, lens)
    print(text)
    if a.write_doc:
        write_doc(a.write_doc, text, "palette_casts" + ("_jpeg" if a.jpeg else "") + ("_bayer" if a.bayer else ""))
        print(f"wrote {a.write_doc}")
    return 0 if met(dict(zip(casts, rows))) else 1


if __name__ == "__main__":
    sys.exit(main())
