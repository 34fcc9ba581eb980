# The camera sensor's limits (world/camera_sensor.py), per camera model: the smallest pole
# size [px: painted columns and rows per band] the detector reads at >= 99 %, and the
# relative RMS of its range beyond the rounding of the painted rows.
# Written by: rs_run roleswitch_sim tools vision_pole_curve --write FILE
measured_by: pole_curve --write ros_ws/src/roleswitch_sim/roleswitch_sim/world/camera_sensor.yaml
date: '2026-12-19'
vision_version: 60a99af11f6d
models:
  ideal:
    min_pixels: 2
    range_sigma: 0.0007
  real_camera:
    min_pixels: 5
    range_sigma: 0.0325
