"""Barcode vision: palette, camera, renderer, detector; errors; truth agreement."""
from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from roleswitch_robot.vision import (
    DEFAULT_PALETTE,
    BarcodeDetector,
    Camera,
    ImageError,
    PaletteError,
    load_palette,
    parse_palette,
)
from roleswitch_sim.vision.measure.truth import paint_distractors, pole_truth
from roleswitch_sim.vision.render import Effects, Pole, Renderer

PAL = load_palette()
CAM = Camera()
DET = BarcodeDetector.from_yaml(DEFAULT_PALETTE)


def view(*poles, obstacles=(), effects=None, cam=CAM):
    return Renderer(PAL, cam, effects).render(0.0, 0.0, 0.0, list(poles), np.array(obstacles, float).reshape(-1, 3))


def at(kind, d, bearing_deg):
    b = math.radians(bearing_deg)
    return Pole(kind, d * math.cos(b), d * math.sin(b))


def test_palette_file_has_the_documented_keys():
    doc = yaml.safe_load(DEFAULT_PALETTE.read_text())
    assert set(doc) == {"colors", "codes", "pole"}
    for c in doc["colors"].values():
        assert set(c) == {"rgb", "hsv_low", "hsv_high"}
    assert all(len(v) == 3 for v in doc["codes"].values())
    assert set(doc["pole"]) == {"band_height", "radius", "base_height"}
    assert {"ENEMY", "BASE", "MINE", "MARKER", "ROBOT_ALIVE", "ROBOT_DEAD"} <= set(PAL.codes)


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d.update(extra=1), "field 'extra': unknown key"),
    (lambda d: d["colors"]["GREEN"].update(rgb=[0, 300, 0]), r"colors.GREEN.rgb': values must be in \[0, 255\]"),
    (lambda d: d["codes"].update(ENEMY=["GREEN", "GREEN", "BLUE"]), "adjacent bands must differ"),
    (lambda d: d["codes"].update(ENEMY=["GREEN", "PINK", "BLUE"]), "unknown colour 'PINK'"),
    (lambda d: d["codes"].update(BASE=list(d["codes"]["ENEMY"])), "already used by another kind"),
    (lambda d: d["codes"].pop("MINE"), "missing kind"),
    (lambda d: d["pole"].update(radius=-0.1), r"pole.radius': must be > 0, got -0.1"),
])
def test_palette_errors_name_the_field(mutate, message):
    doc = yaml.safe_load(DEFAULT_PALETTE.read_text())
    mutate(doc)
    with pytest.raises(PaletteError, match=message):
        parse_palette(doc, "my_palette.yaml")


def test_camera_projection_and_inverse_agree_and_camera_info():
    cam = Camera(tilt=0.2)
    u, v, depth = cam.project(3.0, 1.0, 0.7)
    assert math.atan2(1.0, 3.0) == pytest.approx(cam.bearing(u, v), abs=1e-9)
    assert (0.7 - cam.mount_height) / math.hypot(3.0, 1.0) == pytest.approx(cam.tan_elevation(u, v), abs=1e-9)
    info = Camera().camera_info()
    assert info["width"] == 320 and info["height"] == 240 and len(info["k"]) == 9 and len(info["p"]) == 12
    assert info["k"][0] == pytest.approx(160 / math.tan(math.radians(40)))
    with pytest.raises(ValueError, match="hfov"):
        Camera(hfov=4.0)


@pytest.mark.parametrize("kind", sorted(PAL.codes))
def test_every_kind_is_decoded_at_several_distances_and_bearings(kind):
    for d in (0.9, 2.0, 4.5, 8.0, 11.0):
        for b in (-30.0, -8.0, 0.0, 12.0, 33.0):
            dets = DET.detect(view(at(kind, d, b)), CAM)
            assert len(dets) == 1 and dets[0].kind == kind, (d, b, dets)
            det = dets[0]
            assert det.code == PAL.codes[kind]
            assert math.degrees(abs(det.bearing - math.radians(b))) < 0.5
            assert abs(det.range - d) / d < (0.05 if d <= 4.5 else 0.12)   # one pixel of 11 px at 11 m is 9 %
            assert det.area > 0 and 0 < det.confidence <= 1 and det.box[2] > 0


def test_bearing_is_ccw_positive():
    left = DET.detect(view(at("BASE", 3.0, 20.0)), CAM)[0]
    right = DET.detect(view(at("BASE", 3.0, -20.0)), CAM)[0]
    assert left.bearing > 0 > right.bearing and left.box[0] < right.box[0]


def test_occluded_poles_are_not_misdecoded():
    # an obstacle in front hides the pole's middle: nothing, or the right kind, never a wrong one
    for dy in np.linspace(-0.4, 0.4, 9):
        img = view(at("ENEMY", 6.0, 0.0), obstacles=[(3.0, dy, 0.15)])
        assert all(d.kind == "ENEMY" for d in DET.detect(img, CAM))
    # fully hidden behind a wide obstacle
    assert DET.detect(view(at("ENEMY", 6.0, 0.0), obstacles=[(3.0, 0.0, 0.5)]), CAM) == []
    # a nearer pole half over a farther one: the nearer is decoded, the farther is not mistaken
    dets = DET.detect(view(at("BASE", 3.0, 0.0), Pole("MINE", 6.0, 0.1)), CAM)
    assert [d.kind for d in dets if d.kind not in ("BASE", "MINE")] == []
    assert "BASE" in [d.kind for d in dets]


def test_a_pole_cut_by_the_image_edge_is_rejected():
    edge = math.degrees(CAM.hfov / 2)
    assert DET.detect(view(at("MINE", 3.0, edge)), CAM) == []          # half outside, left edge
    assert DET.detect(view(at("MINE", 3.0, -edge)), CAM) == []         # right edge
    assert DET.detect(view(at("MINE", 0.3, 0.0)), CAM) == []           # ends out of the frame: partial, rejected
    reader = BarcodeDetector(PAL, read_cut_ends=True)                   # the robot's node reads such near poles
    near = reader.detect(view(at("MINE", 0.3, 0.0)), CAM)
    assert [d.kind for d in near] == ["MINE"] and abs(near[0].range - 0.3) < 0.03 and near[0].confidence <= 0.5
    assert reader.detect(view(at("MINE", 0.12, 0.0)), CAM) == []       # only the middle band: not a pole


def test_distractors_give_no_detection():
    rng = np.random.default_rng(3)
    for _ in range(100):
        img = paint_distractors(view(), rng, PAL, n=15)
        assert DET.detect(img, CAM) == []


def test_noise_blur_and_brightness_still_decode():
    for fx in (Effects(noise_sigma=6.0, seed=1), Effects(blur_sigma=0.8), Effects(brightness=0.7),
               Effects(brightness=1.25, noise_sigma=4.0, seed=2)):
        dets = DET.detect(view(at("ROBOT_DEAD", 4.0, 10.0), effects=fx), CAM)
        assert [d.kind for d in dets] == ["ROBOT_DEAD"], fx


@pytest.mark.parametrize("bad, message", [
    (np.zeros((240, 320), np.uint8), r"expected shape \(H, W, 3\) BGR, got \(240, 320\)"),
    (np.zeros((240, 320, 3), np.float32), "expected dtype uint8, got float32"),
    (np.zeros((0, 0, 3), np.uint8), "image is 0x0, the camera is 320x240"),
    (np.zeros((241, 321, 3), np.uint8), "image is 321x241, the camera is 320x240"),
    (np.zeros((240, 320, 4), np.uint8), r"expected shape \(H, W, 3\)"),
    ([[0, 0, 0]], "expected a numpy array"),
])
def test_bad_images_raise_image_error(bad, message):
    with pytest.raises(ImageError, match=message):
        DET.detect(bad, CAM)


def test_truth_marks_poles_full_partial_and_out():
    t = {x.pole.kind: x.state for x in pole_truth(CAM, PAL, 0, 0, 0, [at("BASE", 4.0, 0.0), at("MINE", 4.0, 39.5),
                                                                     at("ENEMY", 4.0, 120.0)])}
    assert t == {"BASE": "full", "MINE": "partial", "ENEMY": "out"}


def test_renderer_is_fast_enough_to_be_an_image_source():
    img = view(at("BASE", 3.0, 0.0))
    assert img.shape == (240, 320, 3) and img.dtype == np.uint8
    big = Camera(width=640, height=480)
    assert view(at("BASE", 3.0, 0.0), cam=big).shape == (480, 640, 3)
    assert [d.kind for d in DET.detect(view(at("BASE", 3.0, 0.0), cam=big), big)] == ["BASE"]


def test_triggers_from_images_agree_with_geometric_triggers():
    """The camera path against the geometric sensor on a fixed sample of scenes. On map 1
    the sample is that of robots blind to the arena (the scenes the 99 % goal was set on):
    the stall-fixed robots spread out and meet more poles at 20-30 m, where a 320 x 240
    camera resolves bands of ~2 px (docs/PERFORMANCE.md §3 gives both figures); the scenes
    must not move when the robots' exploration does, or this would test the exploration."""
    from roleswitch_sim.vision.measure.agreement import agreement
    lab = agreement("lab", "homogeneous", 2, 20000, 2, CAM, seed=1, runs=5)   # runs end when the lab is cleared (~700 iterations: the lab robot sees the mine pole from 6 m)
    map1 = agreement("map1", "homogeneous", 6, 20000, 20, CAM, seed=1, runs=1, visited_map="literal")
    assert lab["samples"] > 2000 and map1["samples"] > 3000
    assert lab["rate"] >= 0.99 and map1["rate"] >= 0.99, (lab, map1)


# ---------------------------------------------------------------- a real camera
def test_the_shipped_palette_has_no_band_pair_that_blends_into_a_third_colour():
    import warnings

    from roleswitch_robot.vision import blend_conflicts, load_palette
    with warnings.catch_warnings():
        warnings.simplefilter("error")            # loading it warns of nothing
        pal = load_palette()
    assert blend_conflicts(pal) == []


def test_a_palette_whose_bands_blend_into_a_third_colour_warns_naming_the_pair(tmp_path):
    from roleswitch_robot.vision import PaletteWarning, blend_conflicts, load_palette
    from roleswitch_robot.vision.palette import DEFAULT_PALETTE
    text = DEFAULT_PALETTE.read_text().replace("ENEMY:       [MAGENTA, GREEN, MAGENTA]", "ENEMY:       [MAGENTA, YELLOW, MAGENTA]")
    assert "[MAGENTA, YELLOW, MAGENTA]" in text
    (tmp_path / "p.yaml").write_text(text)
    with pytest.warns(PaletteWarning, match="code ENEMY: the boundary of MAGENTA and YELLOW blends into ORANGE"):
        pal = load_palette(tmp_path / "p.yaml")
    assert ("ENEMY", "YELLOW", "MAGENTA", "ORANGE") in blend_conflicts(pal)


@pytest.mark.parametrize("setting", ["blur 1.5 px", "motion blur 5 px", "vignetting 40 %", "exposure 0.5",
                                     "exposure 1.5", "white balance +R-B 20 %", "white balance -R+B 20 %",
                                     "white balance +G 20 %", "bayer RGGB", "noise 8", "gamma 0.6", "gamma 1.6",
                                     "jpeg 50"])
def test_every_pole_kind_is_found_within_8_m_under_a_degradation_at_its_worst(setting):
    from roleswitch_sim.vision.camera_model import WORST
    from roleswitch_sim.vision.measure.sweep import sweep
    r = sweep(150, seed=11, models={setting: WORST[setting]}, distractor_scenes=10)[setting]
    assert r["rate"] >= 0.99 and r["false"] + r["distractor_false"] == 0, r
    assert min(found / n for found, n in r["kinds"].values()) >= 0.95, r["kinds"]
    assert r["bearing_deg"] < 0.3 and r["range_err"] < 0.03, r


def test_a_partly_hidden_pole_is_never_read_as_another_kind():
    from roleswitch_sim.vision.measure.sweep import sweep
    r = sweep(150, seed=12, models={}, distractor_scenes=0, occlusion=True)["partial occlusion (no goal)"]
    assert r["false"] == 0 and r["rate"] > 0.5, r


def test_the_camera_model_refuses_out_of_range_settings_by_name():
    from roleswitch_sim.vision.camera_model import CameraModel
    with pytest.raises(ValueError, match="camera model jpeg_quality: out of range, got 101"):
        CameraModel(jpeg_quality=101)
    with pytest.raises(ValueError, match="white_balance"):
        CameraModel(white_balance=(1.0, 0.0, 1.0))


def _calibration_images(folder, model, seed=1):
    import cv2

    from roleswitch_sim.vision.camera_model import degrade
    from roleswitch_sim.vision.render import Pole, Renderer
    ren = Renderer(PAL, CAM)
    rng = np.random.default_rng(seed)
    folder.mkdir()
    for kind in PAL.codes:
        for d in (1.5, 3.0, 5.0):
            cv2.imwrite(str(folder / f"{kind}_{d}m.png"), degrade(ren.render(0, 0, 0, [Pole(kind, d, 0.2)]), model, rng))


def test_palette_calibration_round_trip_recovers_detection_under_a_strong_colour_cast(tmp_path):
    """A tungsten-like cast (R x1.4, B x0.6) under which the shipped palette misses many of
    the poles: calibrated from 18 images of the poles under it, the palette meets the
    goal on fresh scenes."""
    from roleswitch_robot.vision import BarcodeDetector, load_palette
    from roleswitch_robot.vision.calibrate import main
    from roleswitch_sim.vision.camera_model import CameraModel
    from roleswitch_sim.vision.measure.sweep import sweep
    cast = CameraModel(white_balance=(1.4, 1.0, 0.6), noise_sigma=2.0)
    _calibration_images(tmp_path / "poles", cast)
    assert main([str(tmp_path / "poles"), "--out", str(tmp_path / "cal.yaml")]) == 0
    cal = load_palette(tmp_path / "cal.yaml")
    shipped = sweep(120, seed=5, models={"cast": cast}, distractor_scenes=10)["cast"]
    calibrated = sweep(120, seed=5, models={"cast": cast}, distractor_scenes=10,
                       detector=BarcodeDetector(cal, read_cut_ends=True))["cast"]
    assert shipped["rate"] < 0.9                      # the shipped boxes miss some of the cast colours
    assert calibrated["rate"] >= 0.99 and calibrated["false"] + calibrated["distractor_false"] == 0, calibrated
    assert cal.codes == PAL.codes and cal.band_height == PAL.band_height


def test_palette_calibration_refuses_bad_input_in_one_line(tmp_path, capsys):
    from roleswitch_robot.vision.calibrate import main
    assert main([str(tmp_path / "none")]) == 2
    assert "not a folder of images" in capsys.readouterr().err
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "TEAPOT_1.png").write_bytes(b"x")
    assert main([str(tmp_path / "d")]) == 2
    assert "cannot tell the pole's kind from its name" in capsys.readouterr().err
    (tmp_path / "d" / "TEAPOT_1.png").rename(tmp_path / "d" / "ENEMY_1.png")
    assert main([str(tmp_path / "d"), "--out", str(tmp_path / "p.yaml")]) == 2
    assert "ENEMY_1.png: not an image OpenCV can read" in capsys.readouterr().err
    assert not (tmp_path / "p.yaml").exists()


# --- what a widened sweep found; images painted here by hand, not rendered

def _paint_pole(img, kind, x, top, width, band):
    """A pole of `kind` painted as three flat bands (BGR), columns x..x+width, rows top.."""
    for k, name in enumerate(PAL.codes[kind]):
        rgb = next(c.rgb for c in PAL.colours if c.name == name)
        img[top + k * band:top + (k + 1) * band, x:x + width] = rgb[::-1]
    return img


def _backdrop(floor=40, wall=230):
    img = np.full((240, 320, 3), wall, np.uint8)
    img[120:] = floor
    return img


def test_a_horizon_line_in_a_band_colour_does_not_swallow_the_band():
    # demosaicing a dark floor / bright wall edge paints the horizon 1 px tall in a palette
    # colour; where it touched a MINE's blue middle band the band's core became the line
    img = _paint_pole(_backdrop(), "MINE", 150, 102, 12, 12)
    blue = next(c.rgb for c in PAL.colours if c.name == "BLUE")[::-1]
    img[120] = blue                                     # the line crosses the middle band
    dets = DET.detect(img, CAM)
    assert [d.kind for d in dets] == ["MINE"], dets
    img[119] = blue                                     # 2 px tall: still a line
    assert [d.kind for d in DET.detect(img, CAM)] == ["MINE"]


def test_a_speck_of_a_palette_colour_under_a_pole_does_not_hide_it():
    img = _paint_pole(_backdrop(), "BASE", 150, 100, 10, 10)
    colour = {c.name: c.rgb[::-1] for c in PAL.colours}
    img[131:133, 152:158] = colour["YELLOW"]            # a JPEG block's few pixels under the bottom band,
    img[133:135, 152:158] = colour["ORANGE"]            # over a floor of a near hue
    assert [d.kind for d in DET.detect(img, CAM)] == ["BASE"]


def test_a_one_pixel_fringe_column_is_not_read_as_a_pole():
    img = _paint_pole(_backdrop(), "ROBOT_DEAD", 150, 100, 1, 10)   # 30 px tall, 1 px wide
    assert DET.detect(img, CAM) == []
    assert [d.kind for d in DET.detect(_paint_pole(img, "ROBOT_DEAD", 150, 100, 10, 10), CAM)] == ["ROBOT_DEAD"]


def test_the_lens_calibration_round_trips_and_comes_from_camera_info():
    lens = Camera(centre=(163.0, 118.5), distortion=(-0.2, 0.03, 0.001, -0.002, 0.0))
    u, v = np.meshgrid(np.linspace(1, 319, 9), np.linspace(1, 239, 7))
    du, dv = lens.distort(*lens.undistort(u, v))
    assert np.abs(du - u).max() < 1e-6 and np.abs(dv - v).max() < 1e-6
    info = lens.camera_info()
    again = Camera.from_camera_info(info["width"], info["height"], info["k"], info["d"], info["distortion_model"])
    assert again.distortion == lens.distortion and again.centre == pytest.approx(lens.centre)
    assert again.fx == pytest.approx(lens.fx)
    assert Camera.from_camera_info(320, 240, CAM.camera_info()["k"], [0.0] * 5) == CAM
    with pytest.raises(ValueError, match="fx=.* and fy=.* differ"):
        Camera.from_camera_info(320, 240, [200.0, 0, 159.5, 0, 150.0, 119.5, 0, 0, 1])
    with pytest.raises(ValueError, match="distortion_model 'equidistant'"):
        Camera.from_camera_info(320, 240, CAM.camera_info()["k"], [0.1, 0, 0, 0], "equidistant")


def test_a_pole_seen_through_a_barrel_lens_is_placed_by_the_calibration():
    from roleswitch_sim.vision.camera_model import CameraModel, degrade
    model = CameraModel(distortion_k1=-0.2)
    pole = at("ENEMY", 3.0, 32.0)                       # near the edge, where the lens bends most
    img = degrade(view(pole), model, None, CAM)
    (calibrated,) = DET.detect(img, model.calibrated(CAM))
    assert math.degrees(calibrated.bearing) == pytest.approx(32.0, abs=0.3)
    assert calibrated.range == pytest.approx(3.0, rel=0.03)
    (naive,) = DET.detect(img, CAM)                     # the same image read as a pinhole's
    assert abs(math.degrees(naive.bearing) - 32.0) > 2.0


def test_the_widened_sweep_meets_the_goal_on_a_seed_it_was_not_diagnosed_on():
    from roleswitch_sim.vision.measure.sweep import widened
    for family, r in widened(60, seed=5).items():
        assert r["rate"] >= 0.97 and r["false"] == 0, (family, r)


def test_a_detector_floor_refuses_poles_narrower_than_it_by_their_read_range():
    """BarcodeDetector(min_width_px=4): a pole is 2 fx r / depth px wide (4 px at 9.53 m
    here); one at 13 m (2.93 px) is read without the floor and refused with it, one at 6 m
    (6.36 px) is read with both."""
    floored = BarcodeDetector(PAL, min_width_px=4.0)
    assert 2 * CAM.fx * PAL.radius / 4.0 == pytest.approx(9.534, abs=1e-3)
    far, near = view(at("ENEMY", 13.0, 5.0)), view(at("ENEMY", 6.0, 5.0))
    read = DET.detect(far, CAM)
    assert [d.kind for d in read] == ["ENEMY"]
    assert floored.width_px(read[0], CAM) == pytest.approx(2 * CAM.fx * PAL.radius / 13.0, rel=0.12)
    assert floored.detect(far, CAM) == []
    assert [d.kind for d in floored.detect(near, CAM)] == ["ENEMY"] == [d.kind for d in DET.detect(near, CAM)]
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="min_width_px"):
            BarcodeDetector(PAL, min_width_px=bad)
