"""The far field: a pyramid of the map's average colour over the domain grid.

Far ahead, or at grazing angles, one pixel's footprint on the plane covers
metres: more than the trace's coverage can resolve (it clamps footprints to
2 aa_margin so fringes stay inside listed cells), and a single ray per pixel
then samples lines and dashes at random, which shimmers as the camera moves.
The footprint is a long thin parallelogram there, and its two sides fail
differently (shaders/trace.frag, far_mean, finish and the weights;
aerotrace.footprint):

- across, its short side: the trace resolves it exactly up to FAR_FROM
  aa_margin, sharper than any pyramid of metre texels could; from there to
  FAR_ALL aa_margin the pixel blends over to the pyramid's anisotropic
  average of the footprint, which takes it whole beyond;
- along, its long side: the lists reach 2 aa_margin beyond a cell, so a
  line crossing a long footprint is sampled, not averaged.  The traced
  pixel adds what averaging along the long side changes, from the pyramid
  at one filter width: the mean of taps along the long axis minus the tap
  at the hit point.  Lines along the axis do not change along it, so they
  keep the trace's sharpness; lines across it get their average, and where
  the taps swing back and forth (repeated lines across, finer than the
  pyramid holds) the trace's sampled detail gives way to the mean.

Level 0 divides each domain into 2^shift x 2^shift texels (about a metre);
it is baked by the trace itself in smooth mode, one sample per texel whose
coverage is box-filtered over the texel (the trace's own anti-aliasing, with
the footprint of one texel, clamped to 2 aa_margin like any footprint).
Only texels whose cell lists something hold a colour, with coverage 1;
the others hold nothing (coverage 0), and the shader lays the pixel's own
ground colour, filtered as the trace filters it, under the pyramid's
coverage.  So the far field over bare ground is the ground exactly, and a
frame leaves the taps out wherever they can reach no listed block
(app/visibility.py) without changing a pixel.  Level n + 1 averages 2 x 2
texels of level n in linear light, colour premultiplied by coverage: with
the base padded by empty texels to a multiple of 2^LEVELS, every level is an
exact average, so the level of a footprint holds its mean, not an alias.
"""

import math
from dataclasses import dataclass

import moderngl
import numpy as np

from aerotrace.color import linear_to_srgb
from aerotrace.gpu.passes import Passes
from aerotrace.gpu.programs import bind

TEXEL_TARGET = 1.1       # metres: base texels at most this big where the grid allows
LEVELS = 8               # pyramid levels above the base (texels up to 256 base texels)
MAX_SIDE = 8192          # texels per side of the base, at most
GL_SRGB8_ALPHA8 = 0x8C43


@dataclass(frozen=True)
class Layout:
    shift: int           # log2 of base texels per cell side
    texel: float         # metres per base texel
    samples: tuple       # (width, height) texels baked: the grid's
    size: tuple          # (width, height) base texels, padded


def layout(grid, max_size=MAX_SIDE):
    """Texel sizes for a grid, or None when even one texel per cell does not
    fit a texture."""
    side = min(MAX_SIDE, int(max_size))
    shift = max(0, math.ceil(math.log2(grid.cell_size / TEXEL_TARGET)))
    nx, ny = grid.shape
    while shift > 0 and max(nx, ny) << shift > side:
        shift -= 1
    block = 1 << LEVELS
    size = tuple(-(-(n << shift) // block) * block for n in (nx, ny))
    if max(size) > side:
        return None
    return Layout(shift=shift, texel=grid.cell_size / (1 << shift), samples=(nx << shift, ny << shift), size=size)


def pyramid(base, layout):
    """Level 0 (the base, linear RGB and coverage, padded with nothing to
    layout.size) and LEVELS levels of 2 x 2 averages, rows bottom-up."""
    width, height = layout.size
    level = np.zeros((height, width, 4), dtype=np.float32)
    level[:base.shape[0], :base.shape[1]] = base
    levels = [level]
    for _ in range(LEVELS):
        level = (level[0::2, 0::2] + level[1::2, 0::2] + level[0::2, 1::2] + level[1::2, 1::2]) * 0.25
        levels.append(level)
    return levels


_SRGB = np.round(linear_to_srgb(np.linspace(0.0, 1.0, 65536)) * 255.0).astype(np.uint8)


def encode(level):
    """A level (premultiplied linear RGB, coverage) -> RGBA bytes for a
    GL_SRGB8_ALPHA8 texture: the colour through the sRGB curve (the GPU
    decodes and filters it in linear light; through a 16-bit table, fast),
    the coverage linear."""
    rgba = np.empty(level.shape[:2] + (4,), dtype=np.uint8)
    index = np.clip(level[..., :3] * np.float32(65535.0) + np.float32(0.5), 0.0, 65535.0).astype(np.uint16)
    rgba[..., :3] = _SRGB[index]
    rgba[..., 3] = np.round(np.clip(level[..., 3], 0.0, 1.0) * 255.0)
    return rgba.tobytes()


class FarField:
    """The pyramid of one scene as a mipmapped sRGB texture, baked on first
    use by the scene's own trace (the BAKE variant)."""

    def __init__(self, ctx, grid, programs, offscreen, textures):
        self.ctx, self.grid = ctx, grid
        self.programs, self.offscreen, self.textures = programs, offscreen, textures
        self._baked = None        # (texture, layout); False where the grid is too large

    def get(self):
        """(texture, layout), baked on first call; None where the grid is too
        large for one texture."""
        if self._baked is None:
            grid_layout = layout(self.grid, self.ctx.info["GL_MAX_TEXTURE_SIZE"])
            self._baked = False if grid_layout is None else (self._texture(grid_layout), grid_layout)
        return self._baked or None

    def bake(self, grid_layout):
        """The bake pass: texels over the grid, 2^shift per cell side, as an
        (h, w, 4) float32 array (rows bottom-up): linear RGB and coverage 1
        where the texel's cell lists anything, 0 and 0 elsewhere (the
        shader draws the ground there, as the trace does)."""
        variant = self.programs.get("smooth", bake=True)
        variant.set("bake_shift", grid_layout.shift)
        bind(self.textures)
        width, height = grid_layout.samples
        out = np.empty((height, width, 4), dtype=np.float32)
        for top, rgb, tested in self.offscreen.strips(Passes(self.ctx, single=variant), width, height, 1):
            listed = (tested[::-1] > 0)[..., None]
            out[height - top - len(rgb):height - top] = np.concatenate([rgb[::-1] * listed, listed], axis=-1)
        return out

    def levels(self, grid_layout):
        """The pyramid's levels, premultiplied linear RGB and coverage (``pyramid`` of the bake)."""
        return pyramid(self.bake(grid_layout), grid_layout)

    def _texture(self, grid_layout):
        levels = self.levels(grid_layout)
        base = levels[0]
        texture = self.ctx.texture((base.shape[1], base.shape[0]), 4, encode(base), internal_format=GL_SRGB8_ALPHA8)
        texture.build_mipmaps(0, len(levels) - 1)
        for level, data in enumerate(levels[1:], start=1):
            texture.write(encode(data), level=level)
        texture.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
        texture.repeat_x = texture.repeat_y = False
        return texture

    def release(self):
        if self._baked:
            self._baked[0].release()
