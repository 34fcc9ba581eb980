"""The engine's camera sensor (world/camera_sensor.py) on hand-computed scenes, each also
read through the graph's camera path (world_sim's renderer and blob_detector's detector),
and the dead robot's pole as the lab shows it (no ROS)."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import yaml

from roleswitch_robot.core.layout import R_HOLDING, R_MAGNET, R_STATUS, R_TH, R_X, R_Y
from roleswitch_robot.core.percept import KIND_NAMES
from roleswitch_robot.core.status import ALIVE, KILLED
from roleswitch_robot.core.teams import parse_team
from roleswitch_robot.vision import BarcodeDetector, Camera, load_palette
from roleswitch_sim.vision.camera_model import preset
from roleswitch_sim.vision.render import SENSOR_NOISE, Effects, Renderer, render_robot_view
from roleswitch_sim.world import rules
from roleswitch_sim.world.camera_sensor import (
    CameraSensorError,
    _span,
    band_rows,
    camera_sensor,
    load_limits,
    read_range,
    write_limits,
)
from roleswitch_sim.world.maps import load_map
from roleswitch_sim.world.state import Worlds
from roleswitch_sim.world.world_layout import (
    K_ACTIVE,
    K_X,
    K_Y,
    M_STATE,
    M_X,
    M_Y,
    MINE_CARRIED,
    MINE_DELIVERED,
    MINE_GROUND,
    N_WP,
    WP_CAMERA,
    WP_FOV,
)

PAL = load_palette()
CAM = Camera()
DET = BarcodeDetector(PAL, read_cut_ends=True)      # as blob_detector reads (near poles too)
MAP1 = load_map("map1")          # base at (30, 4), a 60 x 45 m arena
BASE = (MAP1.base_x, MAP1.base_y)


def scene(robots, markers=(), spec=MAP1, model="ideal") -> Worlds:
    """A world of `spec` with robots at (x, y, heading) and active markers at (x, y), no
    mine on the ground, the enemy waiting unseen; its robots sense with the camera sensor."""
    w = Worlds(spec, parse_team(f"{len(robots)}/0/0"), 1, seed=1, fov=CAM.hfov, sonar_percept=True,
               camera_sensor=camera_sensor(model, CAM, PAL))
    for i, (x, y, th) in enumerate(robots):
        w.R[0, i, R_X], w.R[0, i, R_Y], w.R[0, i, R_TH] = x, y, th
    w.M[0, :, M_STATE] = MINE_DELIVERED
    for k, (x, y) in enumerate(markers):
        w.K[0, k, K_X], w.K[0, k, K_Y], w.K[0, k, K_ACTIVE] = x, y, 1.0
    return w


def sensed(w: Worlds, i: int = 0, camera: bool = True) -> list[tuple[str, float, float]]:
    """(kind, bearing [deg], range) of robot i's blobs: the camera sensor's, or the plain
    geometry's (the same field of view, no camera)."""
    wp = w.wp.copy()
    if not camera:
        wp[WP_CAMERA] = 0.0
    return [(KIND_NAMES[int(k)], math.degrees(math.atan2(y, x)), r) for k, x, y, r, _ in w.blobs_seen(0, i, wp)]


def seen_by_camera(w: Worlds, i: int = 0, model=None) -> list[tuple[str, float, float]]:
    ren = Renderer(PAL, CAM, Effects(noise_sigma=SENSOR_NOISE, seed=3), model)
    return [(d.kind, math.degrees(d.bearing), d.range) for d in DET.detect(render_robot_view(ren, w, 0, i), CAM)]


def kinds(blobs) -> list[str]:
    return sorted(k for k, _, _ in blobs)


def facing(x, y, at) -> float:
    return math.atan2(at[1] - y, at[0] - x)


def test_a_robot_in_front_of_a_pole_hides_it():
    # robot 0 8 m from the base, robot 1 halfway, on the line between: its pole covers the base's
    x, y = BASE[0], BASE[1] + 8.0
    th = facing(x, y, BASE)
    w = scene([(x, y, th), (x, y - 4.0, th)])
    assert kinds(sensed(w, camera=False)) == ["BASE", "ROBOT_ALIVE"]      # the geometry sees through robots
    assert kinds(sensed(w)) == ["ROBOT_ALIVE"] == kinds(seen_by_camera(w))
    w.R[0, 1, R_X] += 1.0                                                   # stepped aside: both in sight
    assert kinds(sensed(w)) == ["BASE", "ROBOT_ALIVE"] == kinds(seen_by_camera(w))


def test_a_pole_behind_a_pole_is_hidden_and_a_half_hidden_one_is_read_where_it_shows():
    x, y = BASE[0], BASE[1] + 10.0
    th = facing(x, y, BASE)
    w = scene([(x, y, th)], markers=[(x, y - 5.0)])                       # a marker 5 m ahead, the base 10 m
    assert kinds(sensed(w, camera=False)) == ["BASE", "MARKER"]
    assert kinds(sensed(w)) == ["MARKER"] == kinds(seen_by_camera(w))
    # the marker moved 0.1 m aside (its radius): at 5 m it is 7.6 px wide, the base at 10 m
    # 3.8 px; the marker now covers the base's columns on one side only
    w.K[0, 0, K_X] = x + 0.1
    geo = dict((k, b) for k, b, _ in sensed(w, camera=False))
    cam = dict((k, b) for k, b, _ in sensed(w))
    assert sorted(cam) == ["BASE", "MARKER"] == kinds(seen_by_camera(w))
    read = dict((k, b) for k, b, _ in seen_by_camera(w))
    # the base is read off its axis, at the centre of its visible columns, as the detector reads it
    assert abs(cam["BASE"] - read["BASE"]) < 0.35 and abs(cam["BASE"] - geo["BASE"]) > 0.1


@pytest.mark.parametrize("model, depth", [("ideal", 2.2), ("ideal", 2.9), ("ideal", 3.3), ("ideal", 4.1),
                                          ("real_camera", 2.2), ("real_camera", 2.9), ("real_camera", 3.3),
                                          pytest.param("real_camera", 4.1, marks=pytest.mark.xfail(
                                              strict=True, reason="a 4-px sliver beside a nearer pole loses "
                                              "a column to the real camera's blur; the sensor reads it"))])
def test_a_pole_hidden_but_a_sliver_is_read_where_the_detectors_width_test_reads_it(model, depth):
    """The base `depth` ahead and a marker halfway, moved aside 6-14 cm: it uncovers a
    run of the base's columns from 0 to nearly all. The detector refuses a pole whose
    widest band, with a column each side, is under half the width its height implies
    (2 w + 2 < implied), so it reads some slivers under half the painted width (odd
    widths, heights rounded up); the sensor follows the same test, column for column."""
    x, y = BASE[0], BASE[1] + depth
    th = facing(x, y, BASE)
    seen, under_half_read = [], 0
    for off in np.arange(0.06, 0.14, 0.004):
        w = scene([(x, y, th)], markers=[(x + off, y - depth / 2)], model=model)
        sensor, camera = "BASE" in kinds(sensed(w)), "BASE" in kinds(seen_by_camera(w, model=preset(model)))
        assert sensor == camera, (round(off, 3), sensor, camera)
        seen.append(camera)
        # the visible run by hand: the marker's columns cover the base's from the left
        a, b = _span(depth, 0.0, PAL.radius, w.wp)
        ma, mb = _span(depth / 2, -off, PAL.radius, w.wp)
        run = b - max(a, mb) if ma <= a else max(0.0, ma - a)
        under_half_read += camera and run < 0.5 * (b - a)
    assert seen[0] is False and seen[-1] is True
    assert under_half_read > 0                    # the case a half-width rule gets wrong


@pytest.mark.parametrize("depth", [2.0, 4.0, 6.0])
@pytest.mark.parametrize("gap, behind", [(0.2, 0.0), (0.22, 0.3), (0.26, 0.0), (0.4, 0.3)])
def test_two_poles_of_one_code_side_by_side_are_read_as_the_camera_reads_them(depth, gap, behind):
    """Two markers `gap` apart (centre to centre; 0.2 m: touching), one `behind` m farther:
    where their bands join, the detector reads one wider pole at the pair's centre, else
    two; the sensor gives the same count and bearings (a cluster of mines is seen)."""
    x, y = BASE[0] - 8.0, BASE[1] + 8.0
    w = scene([(x, y, 0.0)], markers=[(x + depth, y + gap / 2), (x + depth + behind, y - gap / 2)])
    assert kinds(sensed(w, camera=False)) == ["MARKER", "MARKER"]
    cam = sorted(b for k, b, _ in sensed(w) if k == "MARKER")
    read = sorted(b for k, b, _ in seen_by_camera(w) if k == "MARKER")
    assert len(cam) == len(read) >= 1
    assert np.allclose(cam, read, atol=0.35), (cam, read)


def test_a_dead_robot_beside_a_mine_behind_it_is_read_as_the_camera_reads_it():
    """A dead robot 1.7 m ahead (YELLOW BLUE YELLOW) and two mines side by side (ORANGE
    BLUE ORANGE, one wider pole to the detector) 3 m ahead, stepped aside: the middle bands
    join. While the joint band is narrow enough to stack with the dead robot's end bands
    the detector reads the dead robot; once the mines' columns widen it past that, it reads
    neither (the lab's cluster of mines behind a dead robot). The sensor reads as the camera."""
    x, y = BASE[0] - 8.0, BASE[1] + 8.0
    read_dead = []
    for aside in (0.0, 0.1, 0.15, 0.2, 0.25, 0.3):
        w = scene([(x, y, 0.0), (x + 1.7, y, math.pi / 2)])
        w.R[0, 1, R_STATUS] = KILLED
        for m, lateral in enumerate((aside, aside + 0.2)):
            w.M[0, m, M_X], w.M[0, m, M_Y], w.M[0, m, M_STATE] = x + 3.0, y + lateral, MINE_GROUND
        assert "ROBOT_DEAD" in kinds(sensed(w, camera=False))   # (map 1's robots sense mines nearer)
        cam = "ROBOT_DEAD" in kinds(seen_by_camera(w))
        assert ("ROBOT_DEAD" in kinds(sensed(w))) == cam, aside
        read_dead.append(cam)
    assert read_dead[0] and not all(read_dead), read_dead     # both cases are met


@pytest.mark.parametrize("ahead, aside", [(0.30, 0.0), (0.34, 0.15), (0.45, 0.0), (0.6, 0.15)])
def test_a_mine_in_the_last_half_metre_is_read_as_blob_detector_reads_it(ahead, aside):
    """A mine nearer than 0.48 m leaves the picture at its top and bottom; blob_detector
    reads such poles (read_cut_ends), or a forager would lose its mine before the
    electromagnet's 0.35 m; the sensor reads it too, at the detector's bearing and range."""
    x, y = BASE[0] - 8.0, BASE[1] + 8.0
    w = scene([(x, y, 0.0)])
    w.M[0, 0, M_STATE], w.M[0, 0, M_X], w.M[0, 0, M_Y] = MINE_GROUND, x + ahead, y + aside
    cam, read = sensed(w), seen_by_camera(w)
    assert kinds(cam) == kinds(read) == ["MINE"]
    assert abs(cam[0][1] - read[0][1]) < 0.35 and abs(cam[0][2] - read[0][2]) < 0.02 * read[0][2]


def test_a_pole_half_out_of_the_frame_is_not_read():
    x, y = BASE[0], BASE[1] + 5.0
    half_fov = 0.5 * CAM.hfov
    w = scene([(x, y, facing(x, y, BASE) + half_fov)])           # the base's axis on the frame's edge
    assert kinds(sensed(w, camera=False)) == ["BASE"]              # its centre is (just) in the field of view
    assert sensed(w) == [] and seen_by_camera(w) == []
    # turned so that its whole width is a pixel inside the frame: read by both
    r_px = CAM.fx * PAL.radius / 5.0                               # its half-width: 3.8 px at 5 m
    w.R[0, 0, R_TH] -= math.atan((r_px + 1.5) / CAM.fx)
    assert kinds(sensed(w)) == ["BASE"] == kinds(seen_by_camera(w))


def test_a_pole_below_the_pixel_limit_is_not_read():
    # the base 28 m ahead: its bands painted 1, 2 and 1 rows tall (hand-computed from the
    # rounded rows 122, 121, 119, 118 of the band edges at 0.2, 0.4, 0.6, 0.8 m), under the
    # 2 px the ideal camera's detector needs; 19 m ahead: 2 rows each, read
    wp = np.zeros(N_WP)
    camera_sensor("ideal", CAM, PAL).into(wp)
    assert band_rows(28.0, wp) == 1.0 and band_rows(19.0, wp) == 2.0
    for d, read in ((28.0, False), (19.0, True)):
        w = scene([(BASE[0], BASE[1] + d, -math.pi / 2)])
        assert kinds(sensed(w, camera=False)) == ["BASE"]          # within the 30 m range
        assert kinds(sensed(w)) == kinds(seen_by_camera(w)) == (["BASE"] if read else [])


def test_the_range_is_read_from_the_painted_height():
    # 11.5 m ahead the pole's ends (0.2 and 0.8 m) project to rows 124.97 and 115.03: painted
    # 10 rows for its 9.95 px, so the detector reads it 0.5 % short; the sensor says the same
    wp = np.zeros(N_WP)
    camera_sensor("ideal", CAM, PAL).into(wp)
    f = CAM.fx
    top, bot = round(CAM.cy - f * 0.3 / 11.5), round(CAM.cy + f * 0.3 / 11.5)
    assert read_range(11.5, 11.5, wp) == pytest.approx(11.5 * (f * 0.6 / 11.5) / (bot - top))
    w = scene([(BASE[0], BASE[1] + 11.5, -math.pi / 2)])
    (_, _, r_sensor), = sensed(w)
    (_, _, r_camera), = seen_by_camera(w)
    assert r_sensor == pytest.approx(r_camera, rel=0.005) and r_sensor != pytest.approx(11.5, rel=0.005)


def test_the_camera_sensor_changes_nothing_when_it_is_off():
    w = scene([(20.0, 10.0, 0.3), (24.0, 11.0, 2.0)])
    wp = w.wp.copy()
    wp[WP_CAMERA] = 0.0
    geo = Worlds(MAP1, parse_team("2/0/0"), 1, seed=1, fov=CAM.hfov, sonar_percept=True)
    geo.R[:], geo.M[:], geo.K[:] = w.R, w.M, w.K
    assert np.array_equal(geo.blobs_seen(0, 0), w.blobs_seen(0, 0, wp))


def test_the_limits_file_is_checked_by_field(tmp_path):
    bad = tmp_path / "limits.yaml"
    bad.write_text("models:\n  ideal: {min_pixels: 2.5, range_sigma: 0.0}\n")
    with pytest.raises(CameraSensorError, match=r"models\.ideal\.min_pixels.*whole number"):
        load_limits(bad)
    bad.write_text("models:\n  ideal: {min_pixels: 2, range_sigma: -1}\n")
    with pytest.raises(CameraSensorError, match=r"models\.ideal\.range_sigma"):
        load_limits(bad)
    bad.write_text("models:\n  ideal: {min_pixels: 2, range_sigma: 0.0, margin_px: -1}\n")
    with pytest.raises(CameraSensorError, match=r"models\.ideal\.margin_px"):
        load_limits(bad)
    bad.write_text("models:\n  ideal: {min_pixels: 2, range_sigma: 0.0}\n")
    assert load_limits(bad)["ideal"]["margin_px"] == 1.0          # older files: the edge column,
    assert load_limits(bad)["ideal"]["join_px"] == 0.0            # and poles join when they touch
    with pytest.raises(ValueError, match="no limits for camera model 'fisheye'"):
        camera_sensor("fisheye")


def test_the_limits_written_are_the_limits_read(tmp_path):
    limits = {"ideal": {"min_pixels": 2, "range_sigma": 0.001, "margin_px": 1.0, "join_px": 0.0},
              "real_camera": {"min_pixels": 4, "range_sigma": 0.04, "margin_px": 3.0, "join_px": 3.0}}
    path = tmp_path / "limits.yaml"
    write_limits(path, limits, "test", {"ideal": "v-ideal", "real_camera": "v-real"})
    assert load_limits(path) == {m: {k: float(x) for k, x in v.items()} for m, v in limits.items()}
    assert yaml.safe_load(path.read_text())["vision_version"] == {"ideal": "v-ideal", "real_camera": "v-real"}
    sensor = camera_sensor("real_camera", CAM, PAL, path)
    assert (sensor.min_pixels, sensor.margin_px, sensor.join_px) == (4, 3.0, 3.0)


def test_through_the_real_camera_a_pole_near_the_frames_side_is_kept_where_the_camera_reads_it():
    """The base 4-7 m ahead (depth), moved aside until its outer edge is `gap` px from the
    frame's side. Through the real camera's blur, mosaic and JPEG chroma its colour
    reaches the side from farther in, and the detector refuses a pole cut by a side: from
    3 px in it reads every one, nearer the side only some. The sensor's margin (3 px,
    measured by pole_curve's edge curve) keeps exactly the first."""
    model = preset("real_camera")
    for gap, every in ((1.0, False), (2.0, False), (3.0, True), (4.0, True)):
        sensor_reads = camera_reads = 0
        for depth in (4.0, 5.0, 6.0, 7.0):
            for side in (1.0, -1.0):
                # facing -y from `depth` above the base: its centre column cx - f L / depth, L to the left (+x)
                r_px = CAM.fx * PAL.radius / depth
                lateral = side * (CAM.cx - gap - r_px) * depth / CAM.fx
                w = scene([(BASE[0] - lateral, BASE[1] + depth, -math.pi / 2)], model="real_camera")
                assert kinds(sensed(w, camera=False)) == ["BASE"]
                sensor_reads += kinds(sensed(w)) == ["BASE"]
                camera_reads += "BASE" in kinds(seen_by_camera(w, model=model))
        assert sensor_reads == (8 if every else 0), (gap, sensor_reads)
        assert (camera_reads == 8) == every, (gap, camera_reads)


@pytest.mark.parametrize("model", ["ideal", "real_camera"])
def test_a_dead_robot_before_the_base_is_read_when_its_middle_band_joins_the_bases_end_band(model):
    """A dead robot 1.77 m ahead (YELLOW BLUE YELLOW) and the base 2.15 m ahead (BLUE YELLOW
    BLUE) showing a 7-px strip beside it: the base's BLUE end bands touch the dead robot's
    BLUE middle band in two rows each, so the blobs join; the detector's band core keeps
    the dead robot's band (the strip's rows are under half the joint width) and reads it,
    and the base's chain breaks. The sensor reads the same (a calibration run on the lab
    met this scene for hundreds of samples)."""
    f = CAM.fx
    ox, oy = BASE[0] - (CAM.cx - 183.0) * 2.15 / f, BASE[1] + 2.15     # facing -y: the base's centre at column 183
    dead = (ox + (CAM.cx - 174.5) * 1.77 / f, oy - 1.77)
    w = scene([(ox, oy, -math.pi / 2), (dead[0], dead[1], 0.0)], model=model)
    w.R[0, 1, R_STATUS] = KILLED
    assert kinds(sensed(w, camera=False)) == ["BASE", "ROBOT_DEAD"]
    camera = sorted(set(kinds(seen_by_camera(w, model=preset(model)))))
    assert kinds(sensed(w)) == camera == ["ROBOT_DEAD"]


@pytest.mark.parametrize("model, gap, joined", [("real_camera", 1, True), ("real_camera", 2, True),
                                                ("real_camera", 6, False), ("ideal", 1, False)])
def test_two_poles_a_few_columns_apart_join_through_the_real_camera(model, gap, joined):
    """A dead robot 1.7 m ahead and a mine 2 % farther, `gap` painted columns to its right;
    their middle bands are both BLUE. Through the real camera's blur, mosaic and JPEG the
    gap fills with BLUE (pole_curve's join curve: under half read both up to 3 px) and the detector
    reads neither; the ideal camera's gap stays background from 1 px. The sensor says the
    same as the camera in each case."""
    x, y = BASE[0] - 8.0, BASE[1] + 8.0
    w = scene([(x, y, 0.0), (x + 1.7, y, math.pi / 2)], model=model)
    w.R[0, 1, R_STATUS] = KILLED
    wp = w.wp
    a, b = _span(1.7, 0.0, PAL.radius, wp)
    d2 = 1.734
    half2 = CAM.fx * PAL.radius / d2
    u2 = b + gap + half2                          # its painted columns start at b + gap
    w.M[0, 0, M_X], w.M[0, 0, M_Y], w.M[0, 0, M_STATE] = x + d2, y + (CAM.cx - u2) * d2 / CAM.fx, MINE_GROUND
    assert _span(d2, (CAM.cx - u2) * d2 / CAM.fx, PAL.radius, wp)[0] == b + gap
    assert kinds(sensed(w, camera=False)) == ["MINE", "ROBOT_DEAD"]
    camera = sorted(set(kinds(seen_by_camera(w, model=preset(model)))))
    assert kinds(sensed(w)) == camera == ([] if joined else ["MINE", "ROBOT_DEAD"])


@pytest.mark.parametrize("dead_load, dead_pole_seen", [("keep", True), ("drop", False)])
def test_a_robot_killed_carrying_shows_its_dead_pole_when_it_keeps_its_load(dead_load, dead_pole_seen):
    """The lab robots' load is metal on the magnet: a robot killed carrying keeps it, and
    its dead-robot pole is in sight; with the load dropped where it died, the mine's pole
    stands on the dead robot's and hides it from the camera (the other rule)."""
    lab = dataclasses.replace(load_map("lab"), dead_load=dead_load)
    w = Worlds(lab, parse_team("2/0/0"), 1, seed=1)
    R, M = w.R[0], w.M[0]
    R[0, R_X], R[0, R_Y] = M[0, M_X] + 0.3, M[0, M_Y]           # robot 0 picks up a mine there
    R[0, R_MAGNET] = 1.0
    rules.electromagnets(R, M, w.wp, w.W[0], w.E[0])
    assert R[0, R_HOLDING] == 1.0 and (M[:, M_STATE] == MINE_CARRIED).sum() == 1
    R[0, R_X], R[0, R_Y] = 3.5, 1.8
    rules.die(0, KILLED, R, M, w.wp, w.W[0], w.E[0])
    assert R[0, R_STATUS] == KILLED and (R[0, R_HOLDING] == 1.0) == (dead_load == "keep")
    R[1, R_X], R[1, R_Y], R[1, R_TH] = 1.0, 1.8, 0.0               # robot 1 faces it from 2.5 m
    assert R[1, R_STATUS] == ALIVE
    read = kinds(seen_by_camera(w, i=1))
    assert ("ROBOT_DEAD" in read) == dead_pole_seen, read
    if not dead_pole_seen:
        assert "MINE" in read                                      # the dropped mine's pole in front


def test_the_trigger_log_keeps_the_camera_sensors_bits_beside_the_geometric_ones(tmp_path):
    """world_sim's trigger log: per iteration and live robot, the geometric sensor's and
    the camera sensor's trigger bits in the same world state; here a dead robot behind the
    robot's back is seen by the first only."""
    from roleswitch_sim.nodes.trigger_log import UNKNOWN, TriggerLog
    x, y = BASE[0] - 8.0, BASE[1] + 8.0
    w = scene([(x, y, 0.0), (x - 2.0, y, 0.0)])          # robot 2 two metres behind robot 1
    w.R[0, 1, R_STATUS] = KILLED
    log = TriggerLog(2, MAP1.robot_params().array())
    geometric_wp = w.wp.copy()
    geometric_wp[WP_CAMERA] = 0.0
    geometric_wp[WP_FOV] = 2 * math.pi                   # all round: sees behind
    log.world(0, w, 0, camera_wp=w.wp)
    log.geometric[0] = log._bits(w, 0, geometric_wp)
    log.robot(0, 0, 0)
    log.save(tmp_path / "t.npz")
    z = np.load(tmp_path / "t.npz")
    assert z["camera_sensor"].shape == z["geometric"].shape == (1, 2)
    assert z["geometric"][0, 1] == z["camera_sensor"][0, 1] == UNKNOWN        # the dead robot itself
    assert z["geometric"][0, 0] & 2 and not z["camera_sensor"][0, 0] & 2      # detect_dead only all round


def test_a_detections_box_is_cut_to_the_frame_before_it_is_published():
    """The Blob message's box fields are unsigned; a detection's box can reach beyond the
    image (a pole cut by the frame, read with read_cut_ends; through the real camera a box
    at row -1 ended a robot's process): blob_detector publishes the box cut to the image."""
    from roleswitch_robot.nodes.blob_detector import box_in_frame
    assert box_in_frame((-5, -7, 20, 30), 320, 240) == (0, 0, 15, 23)
    assert box_in_frame((310, 230, 20, 30), 320, 240) == (310, 230, 10, 10)
    assert box_in_frame((12, 40, 6, 18), 320, 240) == (12, 40, 6, 18)
    assert box_in_frame((-9, -9, 3, 3), 320, 240) == (0, 0, 0, 0)


def test_the_occlusion_curve_of_the_ideal_camera_turns_where_the_sensors_width_test_does():
    """pole_curve's occlusion curve (poles hidden behind a nearer pole of no shared colour
    but for a run of columns): the ideal camera reads none with a negative spare (twice
    the run plus 2 px under the width the painted height implies) and every one from 0,
    where the sensor's width test keeps them."""
    from roleswitch_sim.vision.measure.pole_curve import occlusion_curve
    hidden = occlusion_curve("", per_run=4, seed=2, min_run=2)
    assert any(k < 0 for k in hidden) and any(k >= 0 for k in hidden)
    for spare, row in hidden.items():
        assert row["read"] == (row["of"] if spare >= 0 else 0), (spare, row)


def test_pole_curves_classes_split_each_painted_size_by_its_columns_and_rows():
    """The by-class table (kind, painted columns, rows per band) partitions the painted-size
    table: each class's size is the fewer of its columns and rows, and the counts add up."""
    from roleswitch_sim.vision.measure.pole_curve import bias_by_band_rows, curve
    res = curve("real_camera", per_width=6, widths=(3.0, 3.5, 4.0, 4.5))
    by_size: dict = {}
    for (kind, cols, rows), row in res["by_class"].items():
        assert kind in PAL.codes and cols >= 1 and rows >= 1
        got = by_size.setdefault(min(cols, rows), [0, 0])
        got[0], got[1] = got[0] + row["read"], got[1] + row["of"]
    assert by_size == {px: [r["read"], r["of"]] for px, r in res["by_pixels"].items()}
    assert sum(of for _, of in by_size.values()) == 24
    bias = bias_by_band_rows(res["by_class"])
    reads = sum(r["read"] for r in res["by_class"].values())
    assert sum(n for n, _, _ in bias.values()) == reads and all(rms >= abs(mean) for _, mean, rms in bias.values())


def test_pole_curve_measures_a_camera_model_the_sensor_has_no_limits_for():
    """A new camera is measured before its limits exist (pole_curve --camera-model NAME)."""
    from roleswitch_sim.vision.measure.pole_curve import curve, occlusion_curve
    assert "blur 1.5 px" not in load_limits()
    res = curve("blur 1.5 px", per_width=3, widths=(5.0,))
    assert sum(r["of"] for r in res["by_pixels"].values()) == 3
    assert sum(r["of"] for r in occlusion_curve("blur 1.5 px", per_run=1).values()) == 24


def test_the_ideal_cameras_range_is_the_painted_rows_range_at_every_band_height():
    """Through the ideal camera the detector's ends are the painted ends: its read range
    against the painted rows' range is off by well under a percent at 2-6 rows per band."""
    from roleswitch_sim.vision.measure.pole_curve import bias_by_band_rows, curve
    bias = bias_by_band_rows(curve("", per_width=6, widths=(2.5, 3.5, 4.5, 6.0))["by_class"])
    assert set(bias) >= {3, 4, 6} and all(abs(mean) < 0.005 and rms < 0.01 for _, mean, rms in bias.values())


@pytest.mark.parametrize("args, says", [(["--maps", "map9"], "unknown map or camera: map9"),
                                        (["--cameras", "fisheye"], "unknown map or camera: fisheye"),
                                        (["--limits", "/nonexistent/limits.yaml"], "/nonexistent/limits.yaml: cannot read"),
                                        (["--detector-floor", "-1"], "--detector-floor must be a number >= 0 [px], got -1.0")])
def test_the_calibration_refuses_an_unknown_map_camera_or_limits_file_in_one_line(args, says, capsys):
    from roleswitch_sim.vision.measure.calibration import main
    with pytest.raises(SystemExit) as e:
        main(args)
    assert e.value.code == 2 and says in capsys.readouterr().err


def test_a_disagreement_is_named_by_what_the_view_holds_and_who_sees_it():
    """agreement.disagreement_cause on hand-built blob lists (kind, bearing, range, id):
    with fx 190.68 px and r 0.1 m a dead robot 12 m ahead is 3.18 px wide, one 6 m ahead
    6.36 px; the sensor's min_pixels is 4."""
    from roleswitch_robot.core.percept import KIND_ENEMY, KIND_ROBOT_DEAD
    from roleswitch_sim.vision.measure.agreement import disagreement_cause
    far, near, enemy = (KIND_ROBOT_DEAD, 0.0, 12.0, 1.0), (KIND_ROBOT_DEAD, 0.2, 6.0, 2.0), (KIND_ENEMY, 0.0, 5.0, 3.0)

    def cause(sensed, fov, sensor, camera):
        return disagreement_cause(KIND_ROBOT_DEAD, sensed, fov, sensor, camera, 4, CAM, PAL.radius)
    assert cause(False, [enemy], [enemy], [far]).endswith("(a misdecode)")
    assert cause(False, [far], [], [far]) == "the camera reads one narrower than the sensor's min_pixels"
    assert cause(False, [near], [], [near]).startswith("the camera reads one that the sensor finds hidden")
    assert cause(True, [near], [near], []) == "the camera misses one that the sensor keeps"
    assert cause(True, [near], [near], [(KIND_ROBOT_DEAD, 0.2, 7.5, -1.0)]).startswith("both see one")
