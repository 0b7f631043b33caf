"""The contract: every fact that two parts of aerotrace read alike, written
once.  The segment table and the reference read the codes; gpu/packing.py
packs the textures by the layouts; the shaders get all of it as #defines
(``glsl_defines``); the exported page gets the formats and names as its
module contract.js (``page_module``); docs/architecture.md's layout table is
``layout_table``.  Tests hold each of those copies equal to this module.
"""

import json

# --- Files: the format tag each kind of file carries.
MAP_FORMAT = "aerotrace-map/1"         # map files (map/mapfile.py)
PATH_FORMAT = "aerotrace-path/1"       # flight paths (flight/flightpath.py, the page's replay=)
CAMERA_FORMAT = "aerotrace-camera/1"   # camera files (camera.py, the page's screenshots)
WEB_FORMAT = "aerotrace-web/2"         # an exported site's manifest.json (web/site.py)

# --- A segment table's codes.
START_IS_END = 1   # flags: p1 is the free end of an open polyline
END_IS_END = 2     #        p2 is the free end of an open polyline
CAPS = {"round": 0, "butt": 1, "square": 2}
LINE, FILL_EVENODD, FILL_NONZERO = 0, 1, 2           # kind of a polyline
KINDS = {"evenodd": FILL_EVENODD, "nonzero": FILL_NONZERO}   # an area's fill rule by name
# The procedural variation of an area (and of the ground), by name: the
# map file's names, the segment table's codes, method/surfaces.py's octaves.
SURFACE_CODES = {"plain": 0, "asphalt": 1, "concrete": 2, "grass": 3}
ANGLE_STEPS = 32767          # a normal's angle from the chord normal, quantised: steps per 90 degrees

# --- The domain grid (scene/domains.py): a list2 entry's bits.
MARKER = 1 << 31                         # a fill marker, ahead of its area's edges
SEGMENT_BITS = 28
SEGMENT_MASK = (1 << SEGMENT_BITS) - 1   # a segment's number
LENS_SHIFT = SEGMENT_BITS                # bits 28-29: lens(r) + 1 of an area's edge
LEFT_BIT = 1 << 30                       # r lies left of the edge's chord
MARKER_SHIFT = 8                         # a marker's polyline, bits 8-30
MARKER_POLYLINE_MASK = (1 << 23) - 1
WINDING_MASK = 0xFF                      # a marker's winding number at r, int8
MAX_SIDE_CELLS = 1 << 16                 # domains a side: a segment's anchor cell packs i | j << ANCHOR_BITS

# --- The textures (gpu/packing.py), in texture-unit order: format, components, moderngl dtype.
TEXTURES = {"cells": ("R32UI", 1, "u4"), "indices": ("R32UI", 1, "u4"), "segments": ("RGBA32UI", 4, "u4"),
            "styles": ("RGBA32F", 4, "f4"), "blocks": ("R32UI", 1, "u4")}
WRAP_SHIFT = 12            # row-wrapped arrays are at most 1 << 12 = 4096 texels wide
BLOCK_SHIFT = 2
BLOCK = 1 << BLOCK_SHIFT   # cells per block side in the two-level cell table
EMPTY_BLOCK = 0xFFFFFFFF   # a block with nothing listed
CURVED_BLOCK = 1 << 31     # a block texel's bit: its cells list a curved segment
COUNT_BITS = 8             # a cell's texel: offset << COUNT_BITS | styled << STYLED_SHIFT
                           # | covered << COVERED_SHIFT | count
STYLED_SHIFT = 7           # the cell lists a line with dashes or caps
COVERED_SHIFT = 6          # one area covers the cell whole and it lists nothing else
COUNT_MASK = (1 << COVERED_SHIFT) - 1   # the count field's bits
LONG_LIST = COUNT_MASK     # the count field's largest value: a continued list, its length the first entry
MAX_ENTRIES = 1 << (32 - COUNT_BITS)    # list entries in all (the offset's bits)
SEGMENT_TEXELS = 2         # per segment: geometry, then attributes
FLAG_BITS = 2              # attributes .y: polyline << FLAG_BITS | free-end flags
ANCHOR_BITS = MAX_SIDE_CELLS.bit_length() - 1   # attributes .z: anchor cell i | j << ANCHOR_BITS
STYLE_LINE, STYLE_BORDER, STYLE_RINGS, STYLE_DASH, STYLE_REST = range(5)   # texels per polyline style, in order
STYLE_TEXELS = 5

# --- Texture units past the scene's (which take 0.. in TEXTURES' order).
FAR_FIELD_UNIT = len(TEXTURES)     # the far field's first unit
# farfield.glsl's samplers from FAR_FIELD_UNIT on: the coarse pyramid, the fine
# window, the fine blocks' residency (gpu/farfield.py)
FAR_FIELD_SAMPLERS = ("farfield", "farfine", "far_resident")
FAR_FIELD_UNITS = {name: unit for unit, name in enumerate(FAR_FIELD_SAMPLERS, start=FAR_FIELD_UNIT)}
# The first unit neither the scene's textures nor the far field's take: from
# it, what the base pass hands a frame's trace and cover passes
# (shaders/handoff.glsl: the ground colour and the trace's weight, the
# correction along the footprint's long side), and the level below in the far
# field's downsample pass, which runs in no frame.
FREE_UNIT = FAR_FIELD_UNIT + len(FAR_FIELD_SAMPLERS)
HANDOFF_TEXTURES = {"base_under": ("RGBA32F", "f4"), "base_along": ("RGBA32UI", "u4")}   # format, numpy dtype
HANDOFF_UNITS = {name: unit for unit, name in enumerate(HANDOFF_TEXTURES, start=FREE_UNIT)}
DOWNSAMPLE_UNIT = FREE_UNIT        # the level below, in downsample.frag

# --- A frame's passes (gpu/passes.py).  The depth the base pass writes routes
# a pixel to the trace pass of its class: a cell with a dashed or capped line
# (STYLED_SHIFT) has the styled bit of the class, one of a block with a curved
# segment (CURVED_BLOCK) the curved bit; exact in float.
TRACE_DEPTH = 1 / 16
STYLED_CLASS, CURVED_CLASS = 1, 2                     # a trace class's bits
TRACE_CLASSES = [(styled, curved) for curved in (False, True) for styled in (False, True)]   # in class order
TRACE_DEPTHS = [TRACE_DEPTH * (1 + k) for k in range(len(TRACE_CLASSES))]
# The cover pass's depth, after the trace classes': cells one area covers whole.
COVER_DEPTH = TRACE_DEPTH * (1 + len(TRACE_CLASSES))
# A pixel whose traced colour takes the correction along its footprint's long side
# (shaders/pixel.glsl along_corrected) goes to its pass's corrected variant, ALONG_DEPTH
# beyond its depth: the other pixels' passes read no more than the ground under them.
ALONG_DEPTH = TRACE_DEPTH / 2
# Which tiers of the far field a rectangle's taps read (gpu/farfield.py): either, by
# each pixel's level and block (farfield.glsl far_lod); the fine window alone; the coarse pyramid alone.
BOTH_TIERS, FINE_TIER, COARSE_TIER = 0, 1, 2


def trace_depth(styled, curved, corrected=False):
    """The depth of a trace class, of its corrected variant where corrected
    (the base pass computes it alike from TRACE_DEPTHS)."""
    return TRACE_DEPTHS[STYLED_CLASS * int(styled) + CURVED_CLASS * int(curved)] + ALONG_DEPTH * int(corrected)


def cover_depth(corrected=False):
    """The cover pass's depth, of its corrected variant where corrected."""
    return COVER_DEPTH + ALONG_DEPTH * int(corrected)


def later_passes(corrected=False):
    """The passes after a frame's base pass, each trace class's in class
    order and the cover pass's, or their corrected variants: (entry file,
    the variant_defines that select it, its depth)."""
    return ([(TRACE_PASS, {"styled": styled, "curved": curved, "corrected": corrected},
              trace_depth(styled, curved, corrected)) for styled, curved in TRACE_CLASSES]
            + [(COVER_PASS, {"corrected": corrected}, cover_depth(corrected))])


# --- The shaders: the passes, each an entry file of shaders/ with its main()
# over trace.glsl (one pass; a frame's base, trace and cover passes; the
# ground alone; the far field's bake), and the rest.
SINGLE_PASS, BASE_PASS, TRACE_PASS, GROUND_PASS, COVER_PASS, BAKE_PASS = (
    "single_pass.frag", "base_pass.frag", "trace_pass.frag", "ground_pass.frag", "cover_pass.frag", "bake.frag")
PASSES = (SINGLE_PASS, BASE_PASS, TRACE_PASS, GROUND_PASS, COVER_PASS, BAKE_PASS)
FULLSCREEN_VERT, PRESENT_FRAG = "fullscreen.vert", "present.frag"   # every pass's vertices; the picture shown
DOWNSAMPLE_FRAG = "downsample.frag"                                  # the far field's levels, each from the one below
OVERLAY_VERT, OVERLAY_FRAG = "overlay.vert", "overlay.frag"          # the window's on-screen text
FLAT_FRAG, RASTER_FRAG = "flat.frag", "raster.frag"                  # the benchmark's baselines
PEER_GROUND_FRAG, PEER_MESH_VERT, PEER_MESH_FRAG = (                  # its triangle peer: ground, then mesh
    "peer_ground.frag", "peer_mesh.vert", "peer_mesh.frag")
LIGHTS_VERT, LIGHTS_FRAG = (                                        # dusk and night: the lights
    "lights.vert", "lights.frag")
GLSL_VERSION = "#version 330 core"      # every shader's first line
SMOOTH, PAPER = "smooth", "paper"        # the modes: anti-aliased, the paper's binary coverage
MAX_SAMPLES = 16                         # samples to a pixel's side a picture may take (api, gpu/night.py)
MODES = {SMOOTH: 0, PAPER: 1}            # PAPER_MODE's values


def glsl_defines():
    """The contract as GLSL #defines (shaders/layout.glsl documents them)."""
    u = lambda v: f"{int(v):#x}u"
    return {
        "BLOCK_SHIFT": BLOCK_SHIFT, "EMPTY_BLOCK": u(EMPTY_BLOCK), "CURVED_BLOCK": u(CURVED_BLOCK),
        "COUNT_BITS": COUNT_BITS,
        "COUNT_MASK": u(COUNT_MASK), "LONG_LIST": LONG_LIST, "SEGMENT_TEXELS": SEGMENT_TEXELS, "FLAG_BITS": FLAG_BITS,
        "FLAG_MASK": u((1 << FLAG_BITS) - 1), "ANCHOR_BITS": ANCHOR_BITS, "ANCHOR_MASK": u((1 << ANCHOR_BITS) - 1),
        "STYLE_TEXELS": STYLE_TEXELS, "STYLE_LINE": STYLE_LINE, "STYLE_BORDER": STYLE_BORDER,
        "STYLE_RINGS": STYLE_RINGS, "STYLE_DASH": STYLE_DASH, "STYLE_REST": STYLE_REST,
        "STYLED_SHIFT": STYLED_SHIFT, "COVERED_SHIFT": COVERED_SHIFT,
        "MARKER": u(MARKER), "SEGMENT_MASK": u(SEGMENT_MASK), "LEFT_BIT": u(LEFT_BIT),
        "LENS_SHIFT": LENS_SHIFT, "MARKER_SHIFT": MARKER_SHIFT,
        "MARKER_POLYLINE_MASK": u(MARKER_POLYLINE_MASK), "WINDING_MASK": u(WINDING_MASK),
        "ANGLE_STEPS": f"{ANGLE_STEPS}.0",
        "START_IS_END": START_IS_END, "END_IS_END": END_IS_END,
        **{f"CAP_{name.upper()}": code for name, code in CAPS.items()},
        "LINE": LINE, "FILL_EVENODD": FILL_EVENODD,
        **{f"SURFACE_{name.upper()}": code for name, code in SURFACE_CODES.items()},
        "STYLED_CLASS": u(STYLED_CLASS), "CURVED_CLASS": u(CURVED_CLASS),
        "TRACE_DEPTHS": f"float[]({', '.join(repr(d) for d in TRACE_DEPTHS)})", "COVER_DEPTH": repr(COVER_DEPTH),
        "ALONG_DEPTH": repr(ALONG_DEPTH),
        "BOTH_TIERS": BOTH_TIERS, "FINE_TIER": FINE_TIER, "COARSE_TIER": COARSE_TIER,
    }


def page_module():
    """The exported page's contract.js: the formats and names its modules use."""
    constants = {"WEB_FORMAT": WEB_FORMAT, "PATH_FORMAT": PATH_FORMAT, "CAMERA_FORMAT": CAMERA_FORMAT,
                 "SMOOTH": SMOOTH, "PAPER": PAPER, "FULLSCREEN_VERT": FULLSCREEN_VERT,
                 "PRESENT_FRAG": PRESENT_FRAG, "SCENE_TEXTURES": list(TEXTURES), "HANDOFF_UNITS": HANDOFF_UNITS,
                 "HANDOFF_FORMATS": {name: fmt for name, (fmt, _) in HANDOFF_TEXTURES.items()},
                 "FAR_FIELD_UNITS": FAR_FIELD_UNITS, "WRAP_WIDTH": 1 << WRAP_SHIFT}
    return ("// Written by aerotrace export-web from app/contract.py: the facts the page shares with the desktop.\n"
            + "".join(f"export const {name} = {json.dumps(value)};\n" for name, value in constants.items()))


def _names(codes):
    return " / ".join(f"{code} {name}" for name, code in sorted(codes.items(), key=lambda item: item[1]))


def layout_table():
    """The scene's textures as docs/architecture.md tabulates them (Markdown)."""
    bits = lambda mask: int(mask).bit_length()
    contents = {
        "cells": f"for each non-empty block its {BLOCK * BLOCK} cells, row by row: offset << {COUNT_BITS} \\| "
                 f"styled << {STYLED_SHIFT} \\| covered << {COVERED_SHIFT} \\| count into `indices` (list2); styled: "
                 "the cell lists a dashed or capped line; covered: one area covers the cell whole and it lists "
                 f"nothing else; a count of {LONG_LIST} (`LONG_LIST`) is a continued list: its length is the entry "
                 "at offset and its entries follow (`packing.list_indices`; scenes with such a cell compile "
                 "`LONG_LISTS`)",
        "indices": f"list2 entries in draw order: a segment number (bits 0–{SEGMENT_BITS - 1}; for an area's edge, "
                   f"bit {bits(LEFT_BIT) - 1} = the cell's reference point is left of its chord, bits "
                   f"{LENS_SHIFT}–{LENS_SHIFT + 1} = lens(r) + 1), or a fill marker (bit {bits(MARKER) - 1}; the "
                   f"area's polyline number in bits {MARKER_SHIFT}–{MARKER_SHIFT + bits(MARKER_POLYLINE_MASK) - 1}, "
                   f"the winding number at r as int8 in bits 0–{bits(WINDING_MASK) - 1}) ahead of that area's edges",
        "segments": f"texel {SEGMENT_TEXELS}k: float bits of p1.x, p1.y, p2.x, p2.y relative to the corner of the "
                    f"segment's anchor cell; texel {SEGMENT_TEXELS}k+1: the normals' angles from the chord normal "
                    f"as two int16 ({ANGLE_STEPS} = 90°), polyline << {FLAG_BITS} \\| free-end flags "
                    f"({START_IS_END} p1, {END_IS_END} p2), anchor cell i \\| j << {ANCHOR_BITS}, float bits of the "
                    "arc length at p1",
        "styles": f"{STYLE_TEXELS} texels per polyline: line (or fill) colour, border colour (linear RGB, alpha), "
                  "rings (line r0, r1, border b0, b1), dash pattern (on, off, on, off), (dash phase, cap: "
                  f"{_names(CAPS)}, kind: {LINE} line / {_names(KINDS)} fill, surface: {_names(SURFACE_CODES)})",
        "blocks": f"the grid in blocks of {BLOCK} × {BLOCK} cells: the first texel of the block's cells, with bit "
                  f"{bits(CURVED_BLOCK) - 1} set (`CURVED_BLOCK`) where a cell of the block lists a segment whose "
                  f"normals are not its chord's, or `0x{EMPTY_BLOCK:X}` where none of its cells lists anything",
    }
    rows = [f"| {unit} | `{name}` | {fmt} | {contents[name]} |" for unit, (name, (fmt, _, _)) in enumerate(TEXTURES.items())]
    return "\n".join(["| unit | texture | format | contents |", "| --- | --- | --- | --- |", *rows]) + "\n"
