"""Palette calibration in a new lab's light, across the camera's range. The photos and
scenes are painted by measure.painted (shaded cylinders, blurred in linear light, dimmer
with distance, then cast), not by the project's renderer; casts of several directions and
strengths, photos at 1-5 m, scenes at 1-8 m."""
from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from roleswitch_robot.vision import BarcodeDetector, Camera, load_palette
from roleswitch_robot.vision.calibrate import calibrate, collect, find_pole, main, unwrapped_hue
from roleswitch_robot.vision.far_poles import lens_blur
from roleswitch_sim.vision.measure.painted import Lens, pole_photo, pole_scene

PAL, CAM = load_palette(), Camera()
MATCH = math.radians(2.0)


def photos(folder, cast, distances, lens=Lens(), seed=1, kinds=None):
    rng = np.random.default_rng(seed)
    folder.mkdir(exist_ok=True)
    for kind in kinds or PAL.codes:
        for d in distances:
            cv2.imwrite(str(folder / f"{kind}_{d:g}m.png"), pole_photo(PAL, kind, d, CAM, cast, rng, lens))
    return folder


def find_rate(palette, cast, scenes, lens=Lens(), seed=7):
    """(found, poles, false) on `scenes` painted scenes of 1-3 poles at 1-8 m."""
    det = BarcodeDetector(palette, read_cut_ends=True)
    rng = np.random.default_rng(seed)
    found = n = false = 0
    for _ in range(scenes):
        img, poles = pole_scene(PAL, CAM, cast, rng, lens=lens)
        dets = det.detect(img, CAM)
        for kind, bearing, _ in poles:
            found += any(d.kind == kind and abs(d.bearing - bearing) < MATCH for d in dets)
            n += 1
        false += sum(1 for d in dets if not any(d.kind == k and abs(d.bearing - b) < MATCH for k, b, _ in poles))
    return found, n, false


CASES = {   # cast, the photos' distances [m], the lens: what the other tests hold fixed, varied
    "warm": ("warm", (1.5, 2.5, 4.0), Lens()),
    "tungsten, noisy": ("tungsten", (1.0, 3.0, 5.0), Lens(noise=4.0)),
    "cool, bayer": ("cool", (1.5, 2.5, 4.0), Lens(bayer=True)),
    "green, blurred more": ("green", (1.2, 2.0, 5.0), Lens(blur=1.2)),
    "dim": ("dim", (1.5, 3.0, 4.5), Lens(linear=False)),
    "dim warm": ("dim warm", (1.5, 2.5, 4.0), Lens()),
    "cool dim": ("cool dim", (1.0, 2.0, 3.0), Lens()),
}


@pytest.mark.parametrize("case", list(CASES))
def test_the_calibrated_palette_finds_poles_out_to_8_m_in_a_new_labs_light(case, tmp_path):
    """Where the shipped palette finds under 95 %, the palette calibrated from three photos
    per kind finds >= 99 % with no false decode; where it does not, calibrating costs
    nothing (>= 99 %, no false decode either)."""
    cast, distances, lens = CASES[case]
    folder = photos(tmp_path / "poles", cast, distances, lens)
    cal, _ = calibrate(collect(folder, list(PAL.codes)), PAL, check_range=False)
    calibrated = find_rate(cal, cast, 40, lens)
    assert calibrated[0] >= 0.99 * calibrated[1] and calibrated[2] == 0, calibrated
    if case in ("warm", "tungsten, noisy", "cool, bayer"):   # the casts the calibration is for
        shipped = find_rate(PAL, cast, 40, lens)
        assert shipped[0] < 0.95 * shipped[1], shipped


def test_under_the_strongest_cast_the_dull_blue_is_weighed_and_far_poles_are_read(tmp_path):
    """R x1.5, B x0.5: BLUE is so dark that beyond 6 m a BASE, MINE or ROBOT_DEAD pole's
    BLUE band is under 35 % as colourful as its YELLOW or ORANGE bands, which the
    small-pole reader refuses as JPEG ringing (small_poles.MIN_BAND_CHROMA). The
    calibration measures how dull each colour is in this light (the palette's `chroma`)
    and the reader weighs by it: the calibrated palette finds >= 99 %, no false decode,
    and without the weights it would lose those far poles."""
    import dataclasses

    from roleswitch_robot.vision.palette import Palette
    folder = photos(tmp_path / "poles", "strong warm", (1.0, 3.0, 5.0))
    cal, _ = calibrate(collect(folder, list(PAL.codes)), PAL, check_range=False)
    assert cal.colour("BLUE").chroma < 0.6 <= min(c.chroma for c in cal.colours if c.name != "BLUE")
    found, total, false = find_rate(cal, "strong warm", 60)
    assert found >= 0.99 * total and false == 0, (found, total, false)
    unweighed = Palette(tuple(dataclasses.replace(c, chroma=1.0) for c in cal.colours), cal.codes,
                        cal.band_height, cal.radius, cal.base_height)
    assert find_rate(unweighed, "strong warm", 60)[0] < found


def test_a_palettes_chroma_is_checked_and_one_is_the_shipped_behaviour(tmp_path):
    import yaml

    from roleswitch_robot.vision.palette import DEFAULT_PALETTE, PaletteError, parse_palette
    doc = yaml.safe_load(DEFAULT_PALETTE.read_text())
    assert all(c.chroma == 1.0 for c in parse_palette(doc).colours)
    doc["colors"]["BLUE"]["chroma"] = 0.0
    with pytest.raises(PaletteError, match=r"colors\.BLUE\.chroma'.*\(0, 1\]"):
        parse_palette(doc, "p.yaml")


def test_the_readme_claim_on_a_warm_cast():
    """docs/HOWTO.md, palette calibration: under a warm cast (R x1.35, B x0.65), photos at 1.5, 2.5
    and 4 m, in 100 scenes of 1-3 poles at 1-8 m (tools vision_casts --scenes 100 --casts
    warm): the shipped palette finds under 80 %, the calibrated one and the one fitted to
    the near photos' colours alone each find at least 99 %, no false decode; through a
    JPEG 60 the calibrated one finds more of the poles at 6-8 m than the near-only one."""
    from roleswitch_sim.vision.measure.casts import cast_row, rate
    row = cast_row("warm", 100, (1.5, 2.5, 4.0), seed=1)
    f, n = rate(row["shipped"])
    assert f < 0.8 * n
    for name in ("near only", "calibrated"):
        f, n = rate(row[name])
        assert f >= 0.99 * n and row[name]["false"] == 0, (name, row[name])
    jpeg = cast_row("warm", 100, (1.5, 2.5, 4.0), seed=1, lens=Lens(jpeg=60))
    far = {name: jpeg[name]["bands"][(6, 8)][0] for name in ("near only", "calibrated")}
    assert far["calibrated"] > far["near only"], far
    assert jpeg["calibrated"]["false"] == 0


def test_the_report_says_what_the_photos_cover_and_what_the_palette_finds_across_range(tmp_path, capsys):
    folder = photos(tmp_path / "poles", "warm", (1.5, 2.5))
    for f in folder.glob("MINE_2.5m.png"):
        f.unlink()                                                # MINE: one photo only
    assert main([str(folder), "--out", str(tmp_path / "cal.yaml")]) == 0
    out = capsys.readouterr().out
    assert "warning: MINE: one photo only" in out
    assert "warning: ENEMY: all photos within" in out
    assert "lens blur measured" in out and "at 4 px wide" in out
    assert "what the palette finds, on your photos:" in out
    header = next(line for line in out.splitlines() if "1-2 m" in line)
    assert "6-8 m" in header and "8-9.5 m" in header           # the 80-degree camera's full range: 9.5 m
    table = out.split("on scenes made from your photos")[1]
    assert "in all" in table and "ENEMY" in table


def test_the_calibration_refuses_bad_options_in_one_line(tmp_path, capsys):
    folder = photos(tmp_path / "poles", "warm", (2.0,), kinds=["ENEMY"])
    assert main([str(folder), "--hfov", "200"]) == 2
    assert "--hfov 200" in capsys.readouterr().err
    assert main([str(folder), "--jpeg", "101"]) == 2
    assert "--jpeg 101" in capsys.readouterr().err
    assert main([str(folder), "--out", str(tmp_path / "x.yaml")]) == 2       # ENEMY alone misses colours
    assert "no image shows colour(s)" in capsys.readouterr().err
    assert not (tmp_path / "x.yaml").exists()


def test_hues_on_both_sides_of_red_are_one_colour():
    h, mean = unwrapped_hue(np.array([177.0, 178.0, 179.0, 0.0, 1.0, 2.0]))
    assert mean == pytest.approx(179.5, abs=0.01)
    assert list(h) == pytest.approx([177, 178, 179, 180, 181, 182])
    h, mean = unwrapped_hue(np.array([58.0, 60.0, 62.0]))
    assert mean == pytest.approx(60.0) and list(h) == pytest.approx([58, 60, 62])


def test_a_colour_whose_samples_cross_red_is_calibrated_not_refused():
    """A MAGENTA pushed by a warm cast to H 176-179 and 0-2 (both sides of red): one
    colour, its box stopped at H 179, the share left out reported."""
    from roleswitch_robot.vision.calibrate import fit_colour
    rng = np.random.default_rng(0)
    b = rng.integers(0, 40, 400)                              # H 176-179 (B > G) or 0-2 (G > B), R 255
    near = np.stack([np.where(b < 30, 30 - b, 0), np.where(b >= 30, b - 30, 0), np.full(400, 255)], axis=1)
    fit = fit_colour("MAGENTA", near.astype(np.float32), None, np.zeros((1, 3)), None, 179.0, [10.0, 109.0])
    assert fit.h[1] == 179.0 and fit.h[0] > 160 and 0.0 < fit.clamped < 0.5, fit


def test_the_pole_is_found_whole_when_a_band_boundary_blends_into_the_floors_colour():
    """MAGENTA over GREEN blurs through a brown: on a floor of that brown, the boundary's
    rows look like background, and the pole must not split there."""
    img = np.full((240, 320, 3), (60, 90, 120), np.uint8)         # BGR brown floor
    img[60:100, 150:170] = (230, 0, 230)
    img[100:104, 150:170] = (60, 90, 120)                         # the blend, as the floor
    img[104:144, 150:170] = (0, 200, 0)
    x, y, w, h = find_pole(img, "hand-built")
    assert abs(x - 150) <= 1 and abs(y - 60) <= 1 and abs(w - 20) <= 1 and h == 84


def test_the_lens_blur_is_measured_from_the_poles_sides():
    """A bar blurred by a Gaussian of sigma 1.0 px (OpenCV's, not ours): the 20-80 % rise
    of a blurred step is 1.683 sigma."""
    img = np.full((240, 320, 3), 100, np.float32)
    img[40:200, 140:170] = (230, 0, 230)
    img = np.clip(cv2.GaussianBlur(img, (0, 0), 1.0) + 0.5, 0, 255).astype(np.uint8)
    assert lens_blur(img, (140, 40, 30, 160)) == pytest.approx(1.0, abs=0.15)
