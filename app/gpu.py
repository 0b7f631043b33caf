"""GPU side: the scene packed into textures, the trace program, and rendering a
camera into an image (tiled past the framebuffer limit, supersampled on demand).

``pack_scene`` is the one place that knows the texture layouts; they are
documented again, with the same names, at the top of shaders/trace.frag.
"""

import functools
import re
from dataclasses import dataclass
from importlib import resources

import moderngl
import numpy as np

from aerotrace import context, farfield
from aerotrace.domains import GRID_COLOR
from aerotrace.errors import UserError
from aerotrace.image import Frame
from aerotrace.segments import LINE

MODES = {"smooth": 0, "paper": 1}
WRAP_SHIFT = 12            # row-wrapped arrays are 1 << 12 = 4096 texels wide
DEFAULT_TILE = 2048        # pixels per side of one offscreen pass
STRIP_PIXELS = 1 << 22     # output pixels per strip of a streamed image
STYLE_TEXELS = 5           # per polyline, see shaders/trace.frag
TEXTURES = ("cells", "indices", "segments", "styles", "blocks")   # in texture-unit order


def shader_source(name, defines=None):
    """A shader from the installed package, with ``#include "file"`` lines
    resolved and ``#define NAME value`` lines added after its #version."""
    text = resources.files("aerotrace.shaders").joinpath(name).read_text(encoding="utf-8")
    text = re.sub(r'^#include "([^"]+)"\s*$', lambda m: shader_source(m.group(1)), text, flags=re.M)
    if defines:
        head, rest = text.split("\n", 1)
        text = "\n".join([head] + [f"#define {k} {v}" for k, v in defines.items()] + [rest])
    return text


@dataclass(frozen=True)
class PackedScene:
    """Texture contents (numpy arrays, row-wrapped) and the grid's uniforms."""

    blocks: np.ndarray     # (rows, width) uint32: first texel of a block's cells, or EMPTY_BLOCK
    cells: np.ndarray      # (rows, width) uint32: offset << 8 | count, 64 per non-empty block
    indices: np.ndarray    # (rows, width) uint32
    segments: np.ndarray   # (rows, width, 4) uint32
    styles: np.ndarray     # (rows, width, 4) float32
    grid_shape: tuple
    blocks_per_row: int
    cell_size: float
    origin: np.ndarray
    aa_margin: float
    reference: tuple        # the cells' reference point, cell units

    @property
    def nbytes(self):
        return sum(a.nbytes for a in (self.blocks, self.cells, self.indices, self.segments, self.styles))


def wrap_rows(items, max_size):
    """(n, c) array -> (rows, width, c) zero-padded, so item k sits at texel
    (k % width, k // width).  The width is a power of two near the square
    root of n (so the padding is under one row), at most 4096 or the
    driver's limit."""
    items = np.asarray(items)
    limit = min(WRAP_SHIFT, int(max_size).bit_length() - 1)
    square = (max(int(np.ceil(np.sqrt(len(items)))), 1) - 1).bit_length()
    width = 1 << min(limit, square)
    rows = max(-(-len(items) // width), 1)
    if rows > max_size:
        raise UserError(f"{len(items)} items do not fit a {width}x{max_size} texture")
    out = np.zeros((rows * width,) + items.shape[1:], dtype=items.dtype)
    out[:len(items)] = items
    return out.reshape((rows, width) + items.shape[1:])


def shift_of(array):
    """log2 of a row-wrapped array's width."""
    return int(array.shape[1]).bit_length() - 1


MAX_LIST = 255              # candidates a cell may list (8 bits of its texel)
MAX_ENTRIES = 1 << 24       # list entries in all (24 bits of offset)


BLOCK = 8                   # cells per block side in the two-level cell table
EMPTY_BLOCK = 0xFFFFFFFF


def _pack_cells(grid):
    """The two-level cell table: (blocks, cells, blocks per row).  Blocks of
    8 x 8 cells with nothing listed cost one texel; the others hold their 64
    cells, each one texel offset << 8 | count."""
    if grid.count.max(initial=0) > MAX_LIST:
        raise UserError(f"a domain lists {int(grid.count.max())} segments (at most {MAX_LIST}); "
                        f"choose a smaller --cell-size")
    if len(grid.index) >= MAX_ENTRIES:
        raise UserError(f"{len(grid.index)} list entries (at most {MAX_ENTRIES - 1}); choose a larger --cell-size")
    nx, ny = grid.shape
    nbx, nby = -(-nx // BLOCK), -(-ny // BLOCK)
    entry = np.zeros((nby * BLOCK, nbx * BLOCK), dtype=np.uint32)
    entry[:ny, :nx] = ((grid.offset.astype(np.uint32) << 8) | grid.count.astype(np.uint32)).reshape(ny, nx)
    # (block row, block column, row in block, column in block)
    tiles = entry.reshape(nby, BLOCK, nbx, BLOCK).transpose(0, 2, 1, 3).reshape(nby * nbx, BLOCK * BLOCK)
    used = (tiles & 0xFF).any(axis=1)
    blocks = np.full(nby * nbx, EMPTY_BLOCK, dtype=np.uint32)
    blocks[used] = np.arange(used.sum(), dtype=np.uint32) * (BLOCK * BLOCK)
    return blocks, tiles[used].reshape(-1), nbx


def pack_scene(table, grid, max_size=16384):
    """Segment table + domain grid -> the four textures' contents."""
    nx, ny = grid.shape
    mid = (table.p1 + table.p2) / 2
    anchor = np.clip(grid.cell_of(mid), 0, [nx - 1, ny - 1])
    corner = grid.origin + anchor * grid.cell_size
    geometry = np.concatenate([table.p1 - corner, table.p2 - corner], axis=1).astype(np.float32)
    attrs = np.zeros((len(table), 4), dtype=np.uint32)
    alpha = table.alpha.astype(np.int32) & 0xFFFF
    attrs[:, 0] = (alpha[:, 0] | (alpha[:, 1] << 16)).astype(np.uint32)
    attrs[:, 1] = (table.polyline.astype(np.uint32) << 2) | table.flags
    attrs[:, 2] = (anchor[:, 0] | (anchor[:, 1] << 16)).astype(np.uint32)   # 16 bits each: domains.MAX_SIDE
    attrs[:, 3] = table.s0.astype(np.float32).view(np.uint32)
    segments = np.empty((2 * len(table), 4), dtype=np.uint32)
    segments[0::2] = geometry.view(np.uint32)
    segments[1::2] = attrs
    styles = np.zeros((len(table.color), STYLE_TEXELS, 4), dtype=np.float32)
    styles[:, 0] = table.color
    styles[:, 1] = table.border
    styles[:, 2] = table.rings
    styles[:, 3] = table.dash
    styles[:, 4, 0] = table.dash_phase
    styles[:, 4, 1] = table.cap
    styles[:, 4, 2] = table.kind
    styles[:, 4, 3] = table.surface
    styles = styles.reshape(-1, 4)
    blocks, cells, nbx = _pack_cells(grid)
    return PackedScene(
        blocks=wrap_rows(blocks, max_size), cells=wrap_rows(cells, max_size), blocks_per_row=nbx,
        indices=wrap_rows(grid.index, max_size),
        segments=wrap_rows(segments, max_size),
        styles=wrap_rows(styles, max_size),
        grid_shape=(nx, ny), cell_size=grid.cell_size, origin=grid.origin, aa_margin=grid.aa_margin,
        reference=grid.reference)


def _current(method):
    """Make the renderer's context current before a method: a process may
    hold an EGL and an OSMesa context, and GL calls go to whichever was made
    current last."""
    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        context.make_current(self.ctx if method.__name__ != "__init__" else (kwargs.get("ctx") or args[0]))
        return method(self, *args, **kwargs)
    return wrapper


def _set(program, name, value):
    if name in program:   # the compiler may drop an unused uniform
        program[name].value = value


class Renderer:
    """Owns the program and textures for one scene on one context."""

    @_current
    def __init__(self, ctx, table, grid, tile=DEFAULT_TILE):
        self.ctx = ctx
        self.table = table
        self.grid = grid
        self._far = None           # (texture, farfield.Layout), baked on first use
        max_size = ctx.info["GL_MAX_TEXTURE_SIZE"]
        self.scene = pack_scene(table, grid, max_size)
        viewport = ctx.info.get("GL_MAX_VIEWPORT_DIMS", (max_size, max_size))
        self.tile = int(min(tile, max_size, *viewport))
        s = self.scene
        self.textures = [
            self._texture(s.cells[..., None], 1, "u4"), self._texture(s.indices[..., None], 1, "u4"),
            self._texture(s.segments, 4, "u4"), self._texture(s.styles, 4, "f4"),
            self._texture(s.blocks[..., None], 1, "u4")]
        self._programs = {}        # (mode, show_grid, brute_force, far_field, bake) -> (program, vertex array)
        self._fbo = None

    def _variant(self, mode, show_grid=False, brute_force=False, far_field=False, bake=False):
        """The shader variant (program, vertex array) for a mode and grid view,
        compiled on first use: brute_force tests every line segment at every
        pixel (a baseline), far_field blends in the pyramid (which must exist),
        bake is the pyramid's own top-down pass.  Nothing is made current: every
        pass names its variant, so work done lazily in between (the far field's
        bake) cannot change what a pass draws with."""
        key = (mode, bool(show_grid), bool(brute_force), bool(far_field), bool(bake))
        if key not in self._programs:
            defines = {"PAPER_MODE": MODES[mode], "SHOW_GRID": int(show_grid), "BRUTE_FORCE": int(brute_force),
                       "FAR_FIELD": int(far_field), "BAKE": int(bake)}
            program = self.ctx.program(vertex_shader=shader_source("fullscreen.vert"),
                                       fragment_shader=shader_source("trace.frag", defines))
            s = self.scene
            uniforms = {f"shift_{name}": shift_of(getattr(s, name)) for name in TEXTURES}
            uniforms.update({name: unit for unit, name in enumerate(TEXTURES)})
            uniforms.update(
                blocks_per_row=s.blocks_per_row, grid_shape=s.grid_shape, cell_size=s.cell_size,
                aa_margin=s.aa_margin, ref_point=tuple(float(f) * s.cell_size for f in s.reference),
                background=tuple(self.table.background), ground_surface=int(self.table.ground),
                sky=tuple(self.table.sky), grid_color=GRID_COLOR, segment_count=len(self.table),
                line_start=int(np.count_nonzero(self.table.kind[self.table.polyline] != LINE)))
            if far_field:
                layout = self._far[1]
                uniforms.update(farfield=len(TEXTURES), far_texel=layout.texel,
                                far_extent=tuple(float(v) * layout.texel for v in layout.size))
            for name, value in uniforms.items():
                _set(program, name, value)
            self._programs[key] = (program, self.ctx.vertex_array(program, []))
        return self._programs[key]

    @_current
    def far_field(self):
        """The far-field pyramid as (texture, layout), baked on first call;
        None where the grid is too large for one texture."""
        if self._far is None:
            layout = farfield.layout(self.grid, self.ctx.info["GL_MAX_TEXTURE_SIZE"])
            self._far = False if layout is None else (self._far_texture(layout), layout)
        return self._far or None

    @_current
    def bake(self, layout):
        """The bake pass: linear RGB texels over the grid, 2^layout.shift per
        cell side, as an (h, w, 3) float32 array (rows bottom-up)."""
        variant = self._variant("smooth", bake=True)
        _set(variant[0], "bake_shift", layout.shift)
        self._bind_textures(False)
        width, height = layout.samples
        out = np.empty((height, width, 3), dtype=np.float32)
        for top, rgb, _ in self._strips(variant, width, height, 1):
            out[height - top - len(rgb):height - top] = rgb[::-1]
        return out

    def _far_texture(self, layout):
        levels = farfield.pyramid(self.bake(layout), self.table.background, layout)
        base = levels[0]
        texture = self.ctx.texture((base.shape[1], base.shape[0]), 4, farfield.encode(base),
                                   internal_format=farfield.GL_SRGB8_ALPHA8)
        texture.build_mipmaps(0, len(levels) - 1)
        for level, data in enumerate(levels[1:], start=1):
            texture.write(farfield.encode(data), level=level)
        texture.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
        texture.repeat_x = texture.repeat_y = False
        return texture

    def _texture(self, data, components, dtype):
        rows, width = data.shape[:2]
        tex = self.ctx.texture((width, rows), components, np.ascontiguousarray(data).tobytes(), dtype=dtype)
        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        return tex

    def _framebuffer(self, width, height):
        """The offscreen target, at least width x height: one for all tiles, a
        pass draws and reads its lower-left corner."""
        if self._fbo is None or self._fbo.width < width or self._fbo.height < height:
            if self._fbo is not None:
                width, height = max(width, self._fbo.width), max(height, self._fbo.height)
                for obj in (self._fbo, *self._fbo.color_attachments):
                    obj.release()
            self._fbo = self.ctx.framebuffer(color_attachments=[self.ctx.renderbuffer((width, height), 4, dtype="f4")])
        return self._fbo

    def _set_camera(self, program, camera, width, height):
        """A program's uniforms of a camera for a whole image of width x height pixels."""
        dir00, ddx, ddy = camera.rays(width, height)
        s = self.scene
        eye = np.asarray(camera.eye, dtype=np.float64)
        eye_cell = np.floor((eye[:2] - s.origin) / s.cell_size)
        local = eye[:2] - (s.origin + eye_cell * s.cell_size)
        _set(program, "eye_cell", tuple(int(c) for c in eye_cell))
        _set(program, "eye_local", (float(local[0]), float(local[1]), float(eye[2])))
        _set(program, "dir00", tuple(dir00))
        _set(program, "ddx", tuple(ddx))
        _set(program, "ddy", tuple(ddy))

    def _prepare(self, camera, width, height, mode, show_grid, brute_force=False, far_field=False):
        """The variant of a pass with its camera set and textures bound.  The far
        field (smooth mode) is resolved first: its bake on first use is a pass
        of its own."""
        far_field = bool(far_field) and mode == "smooth" and self.far_field() is not None
        variant = self._variant(mode, show_grid, brute_force, far_field)
        self._set_camera(variant[0], camera.validate(), width, height)
        self._bind_textures(far_field)
        return variant

    def _bind_textures(self, far_field):
        for unit, tex in enumerate(self.textures):
            tex.use(unit)
        if far_field:
            self._far[0].use(len(TEXTURES))

    @_current
    def draw(self, framebuffer, camera, size, mode="smooth", show_grid=False, brute_force=False, far_field=False):
        """Trace a whole (width, height) image into a framebuffer of that size
        (the viewer's): linear RGB, and the segments tested in alpha."""
        variant = self._prepare(camera, *size, mode, show_grid, brute_force, far_field)
        self._trace(variant, framebuffer, 0, 0, *size)

    @_current
    def render(self, camera, size, mode="smooth", samples=1, show_grid=False, far_field=False):
        """Render a (width, height) image; samples N traces N x N rays per pixel
        and averages them in linear light; far_field (smooth mode) blends in
        the pyramid where a pixel's footprint outgrows the trace."""
        strips = list(self.strips(camera, size, mode, samples, show_grid, far_field))
        return Frame(rgb=np.concatenate([rgb for rgb, _ in strips]),
                     tested=np.concatenate([tested for _, tested in strips]))

    @_current
    def strips(self, camera, size, mode="smooth", samples=1, show_grid=False, far_field=False):
        """``render``'s image in horizontal strips, top first: (rgb, tested)
        each, top row first.  A strip holds at most STRIP_PIXELS pixels, so an
        image of any size passes through a bounded amount of memory."""
        width, height = size
        n = int(samples)
        variant = self._prepare(camera, width * n, height * n, mode, show_grid, far_field=far_field)
        for _, rgb, tested in self._strips(variant, width, height, n):
            yield rgb, tested

    def _strips(self, variant, width, height, n):
        """Trace a width x height image of n x n rays per pixel with a variant,
        strip by strip from the top, tile by tile across: (top row, rgb,
        tested) per strip, each pixel the average of its n x n rays."""
        step = max(self.tile // n, 1)          # output pixels per tile side
        rows = max(1, min(step, STRIP_PIXELS // width))
        for top in range(0, height, rows):
            th = min(rows, height - top)
            y0 = height - top - th             # GL rows run bottom-up
            rgb = np.empty((th, width, 3), dtype=np.float32)
            tested = np.empty((th, width), dtype=np.float32)
            for x0 in range(0, width, step):
                tw = min(step, width - x0)
                fbo = self._framebuffer(tw * n, th * n)
                self._trace(variant, fbo, x0 * n, y0 * n, tw * n, th * n)
                block = np.frombuffer(fbo.read((0, 0, tw * n, th * n), components=4, dtype="f4"), dtype=np.float32)
                block = block.reshape(th, n, tw, n, 4).mean(axis=(1, 3))[::-1]
                rgb[:, x0:x0 + tw] = block[..., :3]
                tested[:, x0:x0 + tw] = block[..., 3]
            yield top, rgb, tested

    def _trace(self, variant, fbo, x0, y0, width, height):
        """One pass over a width x height block whose lower-left pixel is (x0, y0) of the image."""
        program, vao = variant
        fbo.use()
        self.ctx.viewport = (0, 0, width, height)
        _set(program, "tile_origin", (float(x0), float(y0)))
        vao.render(moderngl.TRIANGLES, vertices=3)

    @_current
    def release(self):
        objects = self.textures + [o for pair in self._programs.values() for o in pair[::-1]]
        objects += [self._far[0]] if self._far else []
        for obj in objects + ([self._fbo, *self._fbo.color_attachments] if self._fbo else []):
            obj.release()

