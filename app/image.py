"""Images: the rendered frame, PNG output, and comparison with a diff picture."""

from dataclasses import dataclass

import numpy as np
from PIL import Image

from app.color import to_rgba8


@dataclass
class Frame:
    """A rendered image: linear RGB (h, w, 3) float32, top row first, and the
    number of segments tested for each pixel (averaged over its samples)."""

    rgb: np.ndarray
    tested: np.ndarray

    def srgb8(self):
        return to_rgba8(self.rgb)


def save_png(path, srgb8):
    Image.fromarray(np.ascontiguousarray(srgb8), "RGB").save(path, format="PNG")


def load_png(path):
    with Image.open(path) as img:
        return np.asarray(img.convert("RGB"))


def difference(a, b):
    """Per-pixel largest channel difference of two uint8 images, in [0, 255]."""
    return np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=-1)


def diff_picture(a, b, gain=8):
    """Grey copy of a with the differences to b in red, amplified by gain."""
    grey = a.astype(np.float32).mean(axis=-1, keepdims=True) * 0.4
    out = np.repeat(grey, 3, axis=-1)
    out[..., 0] = np.clip(out[..., 0] + difference(a, b) * gain, 0, 255)
    return out.astype(np.uint8)
