# The camera sensor's limits (world/camera_sensor.py), per camera model: the smallest pole
# size [px: painted columns and rows per band] the detector reads at >= 99 %, and the
# relative RMS of its range beyond the rounding of the painted rows, and the gap [px] to
# the frame's side from which every pole is read at >= 99 %, and the gap [px] between two
# poles up to which their bands join (the camera reads both of under half of such pairs).
# Written by: rs_run roleswitch_sim tools vision_pole_curve --write FILE
measured_by: pole_curve --write docs/alternatives/camera_sensor_remeasured.yaml
date: '2026-12-25'
vision_version:
  ideal: 761a8139c3cf
  real_camera: 56c4d5efee09
models:
  ideal:
    min_pixels: 2
    range_sigma: 0.0007
    margin_px: 1.0
    join_px: 0.0
  real_camera:
    min_pixels: 4
    range_sigma: 0.0339
    margin_px: 3.0
    join_px: 3.0
