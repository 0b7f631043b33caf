"""Procedural variation of a fill's colour (asphalt, concrete, grass), as
shaders/fill.glsl computes it: value noise on an integer lattice hashed with
32-bit integer arithmetic (the same bits in numpy and GLSL), summed over a few
octaves, each faded out as the pixel's footprint grows past half its
wavelength, so a far pixel gets the average instead of an alias.
"""

import numpy as np

from aerotrace.contract import SURFACE_CODES
from aerotrace.method.coverage import band_coverage, box_filter

PLAIN, ASPHALT, CONCRETE, GRASS = (SURFACE_CODES[n] for n in ("plain", "asphalt", "concrete", "grass"))
# (wavelength m, amplitude, seed) per octave.
OCTAVES = {
    ASPHALT: ((0.35, 0.05, 1), (1.7, 0.035, 2), (9.0, 0.05, 3)),
    CONCRETE: ((0.6, 0.025, 4), (4.0, 0.04, 5)),
    GRASS: ((0.5, 0.07, 6), (3.0, 0.08, 7), (20.0, 0.12, 8)),
}
SLAB = 5.0            # concrete slab side, metres
JOINT = 0.04          # joint width, metres
JOINT_DARKEN = 0.4    # a joint's loss of brightness

_U32 = np.uint32


def lattice_hash(cx, cy):
    """The shader's lattice_hash on int arrays (wrapping uint32 arithmetic)."""
    h = (cx.astype(np.int64).astype(_U32) * _U32(0x27d4eb2d)) ^ (cy.astype(np.int64).astype(_U32) * _U32(0x165667b1))
    h ^= h >> _U32(15)
    h *= _U32(0x2c1b3c6d)
    h ^= h >> _U32(12)
    h *= _U32(0x297a2d39)
    h ^= h >> _U32(15)
    return h


def lattice_value(cx, cy):
    return (lattice_hash(cx, cy) >> _U32(8)).astype(np.float64) / 16777216.0


def value_noise(x):
    """Bilinear-smoothstep value noise at points x (..., 2)."""
    i = np.floor(x)
    f = x - i
    u = f * f * (3 - 2 * f)
    cx, cy = i[..., 0].astype(np.int64), i[..., 1].astype(np.int64)
    a, b = lattice_value(cx, cy), lattice_value(cx + 1, cy)
    d, e = lattice_value(cx, cy + 1), lattice_value(cx + 1, cy + 1)
    top = a + (b - a) * u[..., 0]
    bottom = d + (e - d) * u[..., 0]
    return top + (bottom - top) * u[..., 1]


def variation(surface, pos, jx, jy):
    """Brightness factor of `surface` (scalar or per point) at pos (..., 2),
    map metres, for footprint steps jx, jy."""
    surface = np.broadcast_to(surface, pos.shape[:-1])
    fp = np.maximum(np.hypot(jx[..., 0], jx[..., 1]), np.hypot(jy[..., 0], jy[..., 1]))
    v = np.zeros(pos.shape[:-1])
    for kind, octaves in OCTAVES.items():
        k = surface == kind
        if not k.any():
            continue
        total = np.zeros(np.count_nonzero(k))
        for wave, amplitude, seed in octaves:
            fade = np.clip(2 - 2 * fp[k] / wave, 0.0, 1.0)
            shifted = pos[k] / wave + np.array([seed * 17.0, 0.0])
            total += amplitude * fade * (2 * value_noise(shifted) - 1)
        if kind == CONCRETE:
            to_joint = np.abs(pos[k] - SLAB * np.floor(pos[k] / SLAB + 0.5))
            fw = np.abs(jx[k]) + np.abs(jy[k]) + 1e-6
            joint = np.maximum(band_coverage(to_joint[:, 0], JOINT / 2, box_filter(fw[:, 0])),
                               band_coverage(to_joint[:, 1], JOINT / 2, box_filter(fw[:, 1])))
            total -= JOINT_DARKEN * joint
        v[k] = total
    return 1 + v
