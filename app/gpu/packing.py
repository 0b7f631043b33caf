"""The scene packed into texture contents: pure numpy.  The layouts' bits
and limits are the contract's (aerotrace.contract), which shaders/layout.glsl
documents with the same names and reads as #defines (``shader_defines``).
"""

from dataclasses import dataclass

import numpy as np

from aerotrace.contract import (ANCHOR_BITS, BLOCK, COUNT_BITS, COUNT_MASK, COVERED_SHIFT, CURVED_BLOCK, EMPTY_BLOCK,
                                FLAG_BITS, LONG_LIST, MARKER, MAX_ENTRIES, SEGMENT_MASK, STYLE_BORDER, STYLE_DASH,
                                STYLE_LINE, STYLE_REST, STYLE_RINGS, STYLE_TEXELS, STYLED_SHIFT, TEXTURES, WRAP_SHIFT)
from aerotrace import contract
from aerotrace.method import coverage, surfaces
from aerotrace.errors import UserError


@dataclass(frozen=True)
class PackedScene:
    """Texture contents (numpy arrays, row-wrapped) and the grid's uniforms."""

    blocks: np.ndarray     # (rows, width) uint32: first texel of a block's cells | CURVED_BLOCK, or EMPTY_BLOCK
    cells: np.ndarray      # (rows, width) uint32: offset << COUNT_BITS | styled | covered | count, BLOCK^2 per
                           # non-empty block
    indices: np.ndarray    # (rows, width) uint32
    segments: np.ndarray   # (rows, width, 4) uint32
    styles: np.ndarray     # (rows, width, 4) float32
    grid_shape: tuple
    blocks_per_row: int
    cell_size: float
    origin: np.ndarray
    aa_margin: float
    reference: tuple        # the cells' reference point, cell units
    long_lists: bool        # some cell's list is continued (LONG_LIST): shade.glsl's LONG_LISTS code
    block_classes: np.ndarray   # (nby, nbx, 5) bool: the trace classes a block's cells hold (not a texture:
                                # contract.TRACE_CLASSES order, styled + 2 curved, then covered), for
                                # visibility.Occupancy

    @property
    def nbytes(self):
        return sum(getattr(self, name).nbytes for name in TEXTURES)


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


def _entries(grid):
    """The list entries' fill-marker flags and the segments they name (0 for a marker)."""
    entries = grid.index.astype(np.int64)
    marker = entries >= MARKER
    return marker, np.where(marker, 0, entries & SEGMENT_MASK)


def _any_per_cell(grid, per_entry):
    """Per cell (uint32 0 or 1), whether any of its list entries is flagged."""
    out = np.zeros(grid.cells, dtype=np.uint32)
    np.bitwise_or.at(out, np.repeat(np.arange(grid.cells), grid.count), per_entry.astype(np.uint32))
    return out


def styled_cells(table, grid):
    """Per cell, whether it lists a line with dashes or butt or square caps
    (the costliest code per entry): the frame's trace passes are compiled
    with and without that code (gpu/passes.py)."""
    marker, segment = _entries(grid)
    polyline = table.polyline[segment]
    line = ~marker & (table.kind[polyline] == contract.LINE)
    return _any_per_cell(grid, line & ((table.dash[polyline, 0] > 0)
                                       | (table.cap[polyline] != contract.CAPS["round"])))


def curved_cells(table, grid):
    """Per cell, whether it lists a segment (a line's or an area's edge)
    whose normals are not both its chord's (packed angles not both 0): the
    frame's trace passes are compiled with and without the curve's code
    (gpu/passes.py), and a cell whose block lists only straight segments
    takes the pass without."""
    marker, segment = _entries(grid)
    return _any_per_cell(grid, ~marker & np.any(table.alpha[segment] != 0, axis=1))


def covered_cells(grid):
    """Per cell, whether its list is one fill marker alone: an area covers
    the cell whole (a marker without edges is listed only where its area
    covers the cell) and nothing else is drawn there.  Such a cell needs no
    list walked: the frame's cover pass lays the area's fill alone
    (gpu/passes.py)."""
    marker, _ = _entries(grid)
    first = np.minimum(grid.offset, max(len(grid.index) - 1, 0)).astype(np.int64)
    return ((grid.count == 1) & (marker[first] if len(marker) else False)).astype(np.uint32)


def list_indices(grid):
    """(indices, offsets): list2 as the indices texture holds it.  A list of
    LONG_LIST entries or more is continued: its count field says LONG_LIST,
    its offset points at its length, and its entries follow."""
    long = grid.count >= LONG_LIST
    offsets = grid.offset.astype(np.int64) + np.cumsum(long) - long
    indices = np.insert(grid.index, grid.offset[long].astype(np.int64), grid.count[long].astype(grid.index.dtype))
    if len(indices) >= MAX_ENTRIES:
        raise UserError(f"{len(indices)} list entries (at most {MAX_ENTRIES - 1}); choose a larger --cell-size")
    return indices, offsets


def _pack_cells(grid, offsets, styled, curved, covered):
    """The two-level cell table: (blocks, cells, blocks per row, the trace
    classes each block holds).  Blocks of
    BLOCK x BLOCK cells with nothing listed cost one texel; the others hold their BLOCK^2
    cells, each one texel offset << COUNT_BITS | styled << STYLED_SHIFT
    | covered << COVERED_SHIFT | count
    (offsets from list_indices, count at most LONG_LIST), and their block's
    texel says where, with CURVED_BLOCK where one of them lists a curved
    segment."""
    nx, ny = grid.shape
    nbx, nby = -(-nx // BLOCK), -(-ny // BLOCK)
    entry = np.zeros((nby * BLOCK, nbx * BLOCK), dtype=np.uint32)
    entry[:ny, :nx] = ((offsets.astype(np.uint32) << COUNT_BITS) | (styled << STYLED_SHIFT) | (covered << COVERED_SHIFT)
                       | np.minimum(grid.count, LONG_LIST).astype(np.uint32)).reshape(ny, nx)
    # (block row, block column, row in block, column in block)
    tiles = entry.reshape(nby, BLOCK, nbx, BLOCK).transpose(0, 2, 1, 3).reshape(nby * nbx, BLOCK * BLOCK)
    listed = (tiles & COUNT_MASK) > 0
    used = listed.any(axis=1)
    bent = np.zeros((nby * BLOCK, nbx * BLOCK), dtype=bool)
    bent[:ny, :nx] = curved.reshape(ny, nx) > 0
    bent = bent.reshape(nby, BLOCK, nbx, BLOCK).any(axis=(1, 3)).reshape(-1)
    blocks = np.full(nby * nbx, EMPTY_BLOCK, dtype=np.uint32)
    blocks[used] = (np.arange(used.sum(), dtype=np.uint32) * (BLOCK * BLOCK)) | np.where(bent[used], CURVED_BLOCK, 0)
    dashed = (tiles >> STYLED_SHIFT) & 1 > 0
    whole = (tiles >> COVERED_SHIFT) & 1 > 0
    plain, styled_ = (listed & ~dashed & ~whole).any(axis=1), (listed & dashed).any(axis=1)
    classes = np.stack([plain & ~bent, styled_ & ~bent, plain & bent, styled_ & bent, whole.any(axis=1)],
                       axis=1).reshape(nby, nbx, 5)
    return blocks, tiles[used].reshape(-1), nbx, classes


def pack_scene(table, grid, max_size=16384):
    """Segment table + domain grid -> the textures' contents (TEXTURES)."""
    nx, ny = grid.shape
    mid = (table.p1 + table.p2) / 2
    anchor = np.clip(grid.cell_of(mid), 0, [nx - 1, ny - 1])
    corner = grid.origin + anchor * grid.cell_size
    geometry = np.concatenate([table.p1 - corner, table.p2 - corner], axis=1).astype(np.float32)
    attrs = np.zeros((len(table), 4), dtype=np.uint32)
    alpha = table.alpha.astype(np.int32) & 0xFFFF
    attrs[:, 0] = (alpha[:, 0] | (alpha[:, 1] << 16)).astype(np.uint32)
    attrs[:, 1] = (table.polyline.astype(np.uint32) << FLAG_BITS) | table.flags
    attrs[:, 2] = (anchor[:, 0] | (anchor[:, 1] << ANCHOR_BITS)).astype(np.uint32)
    attrs[:, 3] = table.s0.astype(np.float32).view(np.uint32)
    segments = np.empty((2 * len(table), 4), dtype=np.uint32)
    segments[0::2] = geometry.view(np.uint32)
    segments[1::2] = attrs
    styles = np.zeros((len(table.color), STYLE_TEXELS, 4), dtype=np.float32)
    styles[:, STYLE_LINE] = table.color
    styles[:, STYLE_BORDER] = table.border
    styles[:, STYLE_RINGS] = table.rings
    styles[:, STYLE_DASH] = table.dash
    styles[:, STYLE_REST] = np.stack([table.dash_phase, table.cap, table.kind, table.surface], axis=1)
    styles = styles.reshape(-1, 4)
    indices, offsets = list_indices(grid)
    blocks, cells, nbx, classes = _pack_cells(grid, offsets, styled_cells(table, grid), curved_cells(table, grid),
                                              covered_cells(grid))
    return PackedScene(
        blocks=wrap_rows(blocks, max_size), cells=wrap_rows(cells, max_size), blocks_per_row=nbx,
        indices=wrap_rows(indices, max_size), long_lists=bool((grid.count >= LONG_LIST).any()),
        segments=wrap_rows(segments, max_size),
        styles=wrap_rows(styles, max_size),
        grid_shape=(nx, ny), cell_size=grid.cell_size, origin=grid.origin, aa_margin=grid.aa_margin,
        reference=grid.reference, block_classes=classes)


def shader_defines():
    """The contract's #defines, the surfaces' octaves (method/surfaces.py) and the
    areas' overlap (method/coverage.py)."""
    octaves = {code: " + ".join(f"octave(pos, {wave!r}, {amp!r}, fp, {seed})" for wave, amp, seed in table)
               for code, table in surfaces.OCTAVES.items()}
    return {
        **contract.glsl_defines(),
        **{f"{name.upper()}_OCTAVES": f"({octaves[code]})" for name, code in contract.SURFACE_CODES.items()
           if code in octaves},
        "SLAB": repr(surfaces.SLAB), "JOINT": repr(surfaces.JOINT), "JOINT_DARKEN": repr(surfaces.JOINT_DARKEN),
        "PARALLEL_FROM": repr(coverage.PARALLEL_FROM),
    }
