"""A rendered image, as both renderers (the shader and the numpy reference) return it."""

from dataclasses import dataclass

import numpy as np

from aerotrace.color import to_srgb8


@dataclass
class Frame:
    """A rendered image: linear RGB (h, w, 3) float32, top row first, and the
    number of segments tested for each pixel (averaged over its samples)."""

    rgb: np.ndarray
    tested: np.ndarray

    def srgb8(self):
        return to_srgb8(self.rgb)
