# A written alternative to world/camera_sensor.yaml: the real camera's sensor keeps poles
# painted 3 px (the measured file refuses them: the real camera reads them about half the
# time). Used by: rs_run roleswitch_sim tools vision_calibration --limits THIS_FILE
measured_by: 'by hand: world/camera_sensor.yaml with the real camera''s min_pixels 3 (its other limits as pole_curve measured them)'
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
    min_pixels: 3
    range_sigma: 0.0439
    margin_px: 3.0
    join_px: 3.0
