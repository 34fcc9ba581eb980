"""Measuring the camera path: the detector against ground truth (bench, sweep,
speed_compare, truth) and camera triggers against geometric ones (agreement). Developer
tools; no node imports them (the nodes use vision.render and vision.camera_model)."""
