"""What world_sim perceives the world with, from its parameters: the robots' camera, the
renderer of their images, the camera sensor that publishes blobs (perception
camera_sensor), and the one the trigger log compares the robots' triggers with."""
from __future__ import annotations

import math

from roleswitch_robot.vision import Camera, load_palette

from ..vision.render import Effects, Renderer
from ..world.camera_sensor import CAMERA_MODELS, CameraSensor, camera_sensor


def sensors_of(p: dict) -> tuple[Camera, Renderer, CameraSensor | None, CameraSensor | None]:
    """(camera, renderer, blob sensor or None, trigger-log sensor or None) of world_sim's parameters `p`."""
    camera = Camera(width=p["camera_width"], height=p["camera_height"], hfov=math.radians(p["camera_hfov"]))
    palette = load_palette(p["palette"] or None)
    renderer = Renderer(palette, camera, Effects(noise_sigma=p["image_noise"], seed=p["seed"]), p["camera_model"])
    try:
        blobs = camera_sensor(p["camera_model_name"], camera, palette) if p["perception"] == "camera_sensor" else None
    except ValueError as e:
        raise SystemExit(f"world_sim: parameter perception camera_sensor: {e}") from None
    trigger = camera_sensor(p["camera_model_name"], camera, palette) if p["camera_model_name"] in CAMERA_MODELS \
        else None
    return camera, renderer, blobs, trigger
