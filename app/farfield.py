"""The far field: a pyramid of the map's average colour over the domain grid.

Far ahead, or at grazing angles, one pixel's footprint on the plane covers
metres: more than the trace's coverage can resolve (it clamps footprints to
2 aa_margin so fringes stay inside listed cells), and a single ray per pixel
then samples lines and dashes at random, which shimmers as the camera moves.
There the shader blends in the footprint's average colour from this pyramid
instead (shaders/trace.frag, far_field and far_weight).

Level 0 divides each domain into 2^(shift - 1) x 2^(shift - 1) texels (about
a metre); it is baked by the trace itself in smooth mode, 2 x 2 samples per
texel, each sample box-filtered over its own footprint (the sample spacing).
Level n + 1 averages 2 x 2 texels of level n in linear light: with the base
padded by background texels to a multiple of 2^LEVELS, every level is an
exact average, so the level of a footprint holds its mean, not an alias.
"""

import math
from dataclasses import dataclass

import numpy as np

from app.color import linear_to_srgb

BAKE_STEP = 0.6          # metres: at most this between bake samples
LEVELS = 8               # pyramid levels above the base (texels up to 256 base texels)
MAX_SIDE = 8192          # texels per side of the base, at most
GL_SRGB8_ALPHA8 = 0x8C43


@dataclass(frozen=True)
class Layout:
    shift: int           # log2 of bake samples per cell side
    texel_shift: int     # log2 of base texels per cell side
    texel: float         # metres per base texel
    samples: tuple       # (width, height) bake samples over the grid
    size: tuple          # (width, height) base texels, padded


def layout(grid, max_size=MAX_SIDE):
    """Sample and texel sizes for a grid, or None when even one texel per cell
    does not fit a texture."""
    side = min(MAX_SIDE, int(max_size))
    shift = max(0, math.ceil(math.log2(grid.cell_size / BAKE_STEP)))
    texel_shift = max(shift - 1, 0)
    nx, ny = grid.shape
    while texel_shift > 0 and max(nx, ny) << texel_shift > side:
        shift, texel_shift = shift - 1, texel_shift - 1
    block = 1 << LEVELS
    size = tuple(-(-(n << texel_shift) // block) * block for n in (nx, ny))
    if max(size) > side:
        return None
    return Layout(shift=shift, texel_shift=texel_shift, texel=grid.cell_size / (1 << texel_shift),
                  samples=(nx << shift, ny << shift), size=size)


def texels(samples, layout):
    """Bake samples (h, w, 3), rows bottom-up -> base texels (unpadded), the
    mean of each texel's samples."""
    k = 1 << (layout.shift - layout.texel_shift)
    h, w = samples.shape[0] // k, samples.shape[1] // k
    return samples.reshape(h, k, w, k, 3).mean(axis=(1, 3))


def pyramid(base, background, layout):
    """Level 0 (the base padded with the background to layout.size) and
    LEVELS levels of 2 x 2 averages, linear RGB, rows bottom-up."""
    width, height = layout.size
    level = np.empty((height, width, 3), dtype=np.float32)
    level[...] = np.asarray(background, dtype=np.float32)
    level[:base.shape[0], :base.shape[1]] = base
    levels = [level]
    for _ in range(LEVELS):
        h, w = level.shape[0] // 2, level.shape[1] // 2
        level = level.reshape(h, 2, w, 2, 3).mean(axis=(1, 3))
        levels.append(level)
    return levels


def encode(level):
    """Linear RGB level -> sRGB8 RGBA bytes for a GL_SRGB8_ALPHA8 texture
    (the GPU filters it in linear light)."""
    rgba = np.full(level.shape[:2] + (4,), 255, dtype=np.uint8)
    rgba[..., :3] = np.round(linear_to_srgb(level) * 255.0)
    return rgba.tobytes()
