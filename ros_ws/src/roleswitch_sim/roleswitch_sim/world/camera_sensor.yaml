# The camera sensor's limits (world/camera_sensor.py), per camera model: the smallest pole
# size [px: painted columns and rows per band] the detector reads at >= 99 %, and the
# relative RMS of its range beyond the rounding of the painted rows, and the gap [px] to
# the frame's side from which every pole is read at >= 99 %, and the gap [px] between two
# poles up to which their bands join (the camera reads both of under half of such pairs).
# Written by: rs_run roleswitch_sim tools vision_pole_curve --write FILE
measured_by: pole_curve --write ros_ws/src/roleswitch_sim/roleswitch_sim/world/camera_sensor.yaml
date: '2026-12-23'
vision_version:
  ideal: 37f2ac15ffbb
  real_camera: b25928b316d3
models:
  ideal:
    min_pixels: 2
    range_sigma: 0.0007
    margin_px: 1.0
    join_px: 0.0
  real_camera:
    min_pixels: 4
    range_sigma: 0.0439
    margin_px: 3.0
    join_px: 3.0
