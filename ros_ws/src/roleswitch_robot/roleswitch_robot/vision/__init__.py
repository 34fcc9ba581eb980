"""Cognachrome-like barcode vision (no rclpy): palette, pinhole camera, detector."""
from .camera import Camera
from .detector import BarcodeDetector, Detection, ImageError, detections_to_blobs
from .palette import (
                      DEFAULT_PALETTE,
                      Colour,
                      Palette,
                      PaletteError,
                      PaletteWarning,
                      blend_conflicts,
                      load_palette,
                      parse_palette,
)

__all__ = ["DEFAULT_PALETTE", "BarcodeDetector", "Camera", "Colour", "Detection", "ImageError", "Palette",
           "PaletteError", "PaletteWarning", "blend_conflicts", "detections_to_blobs", "load_palette", "parse_palette"]
