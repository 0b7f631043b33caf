"""Colours: map files give sRGB hex strings; the renderer blends in linear light."""

import re

import numpy as np

_HEX = re.compile(r"^#([0-9a-fA-F]{6}|[0-9a-fA-F]{8})$")


def parse_hex(text):
    """'#rrggbb' or '#rrggbbaa' -> (r, g, b, a) sRGB floats in [0, 1], or None if malformed."""
    if not isinstance(text, str) or not _HEX.match(text):
        return None
    digits = text[1:] + ("ff" if len(text) == 7 else "")
    return tuple(int(digits[i:i + 2], 16) / 255.0 for i in range(0, 8, 2))


def srgb_to_linear(c):
    """IEC 61966-2-1 transfer function, inverse direction."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(c):
    """IEC 61966-2-1 transfer function."""
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, c * 12.92, 1.055 * c ** (1 / 2.4) - 0.055)


LUMA = (0.2126, 0.7152, 0.0722)     # Rec. 709 weights of R, G, B in luminance (of linear light) or luma (of sRGB values)


_CHUNK = 1 << 18      # pixels converted at a time: float64 temporaries stay a few MB


def to_srgb8(linear_rgb):
    """Linear float image (h, w, 3) -> sRGB uint8 image (h, w, 3)."""
    linear_rgb = np.asarray(linear_rgb)
    out = np.empty(linear_rgb.shape, dtype=np.uint8)
    flat, dest = linear_rgb.reshape(-1, 3), out.reshape(-1, 3)
    for k in range(0, len(flat), _CHUNK):
        dest[k:k + _CHUNK] = np.round(linear_to_srgb(flat[k:k + _CHUNK]) * 255.0)
    return out
