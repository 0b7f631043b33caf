"""The trace program: its compile-time variants for one packed scene, the
scene's uniforms (set once per variant) and a camera's (set per pass)."""

import re
from importlib import resources

import moderngl
import numpy as np

from aerotrace import stopping
from aerotrace.gpu import footprint
from aerotrace.scene.domains import GRID_COLOR
from aerotrace.gpu.packing import shader_defines, shift_of
from aerotrace.contract import (FAR_FIELD_UNIT, FAR_FIELD_UNITS, FULLSCREEN_VERT, GLSL_VERSION, LINE, MODES,
                                SINGLE_PASS, SMOOTH, TEXTURES)


def _included(name):
    """A file of shaders/ with its ``#include "file"`` lines resolved."""
    text = resources.files("aerotrace.shaders").joinpath(name).read_text(encoding="utf-8")
    return re.sub(r'^#include "([^"]+)"\s*$', lambda m: _included(m.group(1)), text, flags=re.M)


def shader_source(name, defines=None):
    """A shader from the installed package, its includes resolved and
    ``#define NAME value`` lines added after its first line, the contract's
    GLSL_VERSION (the web export puts GLSL ES's preamble in its place)."""
    head, rest = _included(name).split("\n", 1)
    if head.strip() != GLSL_VERSION:
        raise ValueError(f"{name}: expected {GLSL_VERSION!r} as its first line, got {head!r}")
    return "\n".join([head] + [f"#define {k} {v}" for k, v in (defines or {}).items()] + [rest])


def camera_uniforms(packed, camera, width, height):
    """A camera's uniforms for a whole image of width x height pixels: rays,
    and the eye relative to its cell's corner (float32 stays exact far from
    the map's origin)."""
    dir00, ddx, ddy = camera.rays(width, height)
    eye = np.asarray(camera.eye, dtype=np.float64)
    eye_cell = np.floor((eye[:2] - packed.origin) / packed.cell_size)
    local = eye[:2] - (packed.origin + eye_cell * packed.cell_size)
    return {"eye_cell": tuple(int(c) for c in eye_cell), "eye_local": (float(local[0]), float(local[1]), float(eye[2])),
            "dir00": tuple(dir00), "ddx": tuple(ddx), "ddy": tuple(ddy)}


def bind(textures, far_textures=()):
    """The scene's textures on their units, and the far field's after them
    (contract.FAR_FIELD_SAMPLERS' order)."""
    for unit, tex in enumerate(textures):
        tex.use(unit)
    for unit, tex in enumerate(far_textures, start=FAR_FIELD_UNIT):
        tex.use(unit)


class Variant:
    """One compiled variant: its program and vertex array (a full-screen triangle)."""

    def __init__(self, ctx, entry, defines, uniforms):
        self.ctx = ctx
        with stopping.held():          # a signal in the middle crashes the compiler
            self.program = ctx.program(vertex_shader=shader_source(FULLSCREEN_VERT),
                                       fragment_shader=shader_source(entry, defines))
        self.vao = ctx.vertex_array(self.program, [])
        # The uniforms the compiler kept, looked up once: `name in program`
        # walks every member, and a frame sets dozens.
        self._uniforms = {name: self.program[name] for name in self.program
                          if isinstance(self.program[name], moderngl.Uniform)}
        self.set_all(uniforms)

    def set(self, name, value):
        uniform = self._uniforms.get(name)
        if uniform is not None:   # the compiler may drop an unused uniform
            uniform.value = value

    def set_all(self, uniforms):
        for name, value in uniforms.items():
            self.set(name, value)

    def draw(self, fbo, x0, y0, width, height):
        """One pass over a width x height block whose lower-left pixel is (x0, y0) of the image."""
        fbo.use()
        self.ctx.viewport = (0, 0, width, height)
        self.set("tile_origin", (float(x0), float(y0)))
        self.vao.render(moderngl.TRIANGLES, vertices=3)

    def draw_at(self, fbo, x0, y0, width, height):
        """One pass over the rectangle of the framebuffer itself from (x0, y0):
        its pixels are the image's (gl_FragCoord, tile_origin 0)."""
        fbo.use()
        self.ctx.viewport = (x0, y0, width, height)
        self.set("tile_origin", (0.0, 0.0))
        self.vao.render(moderngl.TRIANGLES, vertices=3)

    def release(self):
        self.vao.release()
        self.program.release()


def scene_uniforms(packed, table):
    """The uniforms of one packed scene that every variant shares (the web
    export writes the same into its manifest)."""
    uniforms = {f"shift_{name}": shift_of(getattr(packed, name)) for name in TEXTURES}
    uniforms.update({name: unit for unit, name in enumerate(TEXTURES)})
    uniforms.update(
        blocks_per_row=packed.blocks_per_row, grid_shape=tuple(packed.grid_shape), cell_size=packed.cell_size,
        aa_margin=packed.aa_margin, fringe=packed.aa_margin,
        ref_point=tuple(float(f) * packed.cell_size for f in packed.reference),
        grid_origin=tuple(float(v) for v in packed.origin),
        background=tuple(table.background), sky=tuple(table.sky), ambient=1.0, extinction=0.0,
        grid_color=GRID_COLOR, segment_count=len(table),
        line_start=int(np.count_nonzero(table.kind[table.polyline] != LINE)))
    return uniforms


def scene_defines(table, packed):
    """The #defines of one scene: its ground's surface and the surfaces its
    areas use, a bit per code (the trace compiles only those surfaces'
    code), and whether a cell's list is continued (contract.LONG_LIST)."""
    used = np.unique(table.surface[table.kind != LINE]).astype(int)
    return {"GROUND_SURFACE": int(table.ground), "AREA_SURFACES": int(np.bitwise_or.reduce(1 << used, initial=0)),
            "LONG_LISTS": int(packed.long_lists)}


def variant_defines(mode=SMOOTH, show_grid=False, brute_force=False, far_field=False, styled=True, taps=True,
                    curved=True, tier=0, floor=0.0, corrected=False):
    """The #defines that select one variant of a pass (beside the scene's
    shader_defines); taps=False: the far field without its taps, for a
    frame whose taps cannot reach the map; curved=False: a trace for blocks
    whose segments are all straight; tier, the far field's tiers its taps
    read (contract.BOTH_TIERS, FINE_TIER, COARSE_TIER); floor, metres that
    every footprint of its pixels is at least as long as (visibility.Rect);
    corrected, a trace or cover pass's variant for the pixels whose traced
    colour takes the correction along the footprint's long side
    (contract.ALONG_DEPTH)."""
    return {"PAPER_MODE": MODES[mode], "SHOW_GRID": int(show_grid), "BRUTE_FORCE": int(brute_force),
            "FAR_FIELD": int(bool(far_field)), "FAR_TAPS": int(bool(taps)), "TRACE_STYLED": int(bool(styled)),
            "TRACE_CURVED": int(bool(curved)), "FAR_TIER": int(tier), "FOOTPRINT_FLOOR": repr(float(floor)),
            "CORRECTED": int(bool(corrected))}


def far_field_uniforms(layout):
    """The far-field pyramid's uniforms for a farfield.Layout (far_scale:
    one sample a pixel; a supersampled render sets its own)."""
    return {**FAR_FIELD_UNITS,
            "far_texel": layout.texel, "far_scale": 1.0,
            "far_extent": tuple(float(v) * layout.texel for v in layout.size),
            "far_coarse": float(layout.coarse), "far_fine": float(layout.coarse),
            "far_block": layout.block_side}


class Programs:
    """The variants of one packed scene, compiled on first use.  Nothing is
    made current: every pass names its variant, so work done lazily in
    between (the far field's bake) cannot change what a pass draws with."""

    def __init__(self, ctx, packed, table):
        self.ctx = ctx
        self._variants = {}
        self._uniforms = scene_uniforms(packed, table)
        self._defines = {**shader_defines(), **footprint.shader_defines(), **scene_defines(table, packed)}

    def get(self, mode=SMOOTH, show_grid=False, brute_force=False, far_field=None, frame_pass=SINGLE_PASS,
            styled=True, taps=True, curved=True, tier=0, floor=0.0, corrected=False):
        """The variant of a pass (PASSES) for a mode and grid view:
        brute_force tests every line segment at every pixel (a baseline),
        far_field (a farfield.Layout) blends in the pyramid (taps=False:
        pixels whose taps can reach no listed block); styled=False leaves out
        the code of dashes and caps (for cells that list none), curved=False
        the curve's (for blocks of straight segments); tier, the far field's
        tiers the taps read; floor, the footprints' least long side (the
        ground's octaves no longer than it are left out); corrected, a later
        pass's variant for pixels corrected along the footprint's long side."""
        key = (mode, bool(show_grid), bool(brute_force), far_field, frame_pass, bool(styled), bool(taps),
               bool(curved), int(tier), float(floor), bool(corrected))
        if key not in self._variants:
            defines = {**self._defines, **variant_defines(mode, show_grid, brute_force, far_field is not None,
                                                             styled, taps, curved, tier, floor, corrected)}
            uniforms = dict(self._uniforms)
            if far_field is not None:
                uniforms.update(far_field_uniforms(far_field))
            self._variants[key] = Variant(self.ctx, frame_pass, defines, uniforms)
        return self._variants[key]

    def release(self):
        for variant in self._variants.values():
            variant.release()
