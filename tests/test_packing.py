"""The CPU-GPU contract: pack_scene's textures, decoded in numpy the way
shaders/layout.glsl decodes them with the #defines it is compiled with, give
back the segment table and the domain grid."""

import numpy as np
import pytest

from aerotrace import contract
from aerotrace.map import mapfile
from aerotrace.scene import build
from aerotrace.gpu import packing
from helpers import MAPS


def defines():
    """shader_defines as numbers (GLSL's 0x...u literals and floats)."""
    out = {}
    for name, value in packing.shader_defines().items():
        text = str(value)
        try:
            out[name] = int(text.rstrip("u"), 0)
        except ValueError:
            try:
                out[name] = float(text)
            except ValueError:
                out[name] = text          # an expression (surface octaves)
    return out


def fetch(texture, k):
    """texelFetch(texture, texel(k, shift)): row-wrapped at a power-of-two width."""
    shift = int(texture.shape[1]).bit_length() - 1
    return texture[k >> shift, k & ((1 << shift) - 1)]


@pytest.fixture(scope="module", params=["filled", "styled"])
def packed(request):
    sc = build.from_map(mapfile.from_dict(MAPS[request.param], request.param), cell_size=1.5)
    # A small texture limit wraps every array over several rows.
    return sc, packing.pack_scene(sc.table, sc.grid, max_size=64), defines()


def test_cells_decode_to_the_grids_lists(packed):
    sc, p, d = packed
    grid = sc.grid
    nx, ny = grid.shape
    side = (1 << d["BLOCK_SHIFT"]) - 1
    t = sc.table
    bent = {}      # block -> whether a cell of it lists a curved segment
    for j in range(ny):
        for i in range(nx):
            c = j * nx + i
            segments = [e & d["SEGMENT_MASK"] for e in grid.index[grid.offset[c]:grid.offset[c] + grid.count[c]]
                        if e < d["MARKER"]]
            key = (j >> d["BLOCK_SHIFT"], i >> d["BLOCK_SHIFT"])
            bent[key] = bent.get(key, False) or any((t.alpha[s] != 0).any() for s in segments)
    for j in range(ny):
        for i in range(nx):
            block = int(fetch(p.blocks, (j >> d["BLOCK_SHIFT"]) * p.blocks_per_row + (i >> d["BLOCK_SHIFT"])))
            if block != d["EMPTY_BLOCK"]:
                assert bool(block & d["CURVED_BLOCK"]) == bent[j >> d["BLOCK_SHIFT"], i >> d["BLOCK_SHIFT"]]
                block &= ~d["CURVED_BLOCK"]
            head = 0 if block == d["EMPTY_BLOCK"] else int(
                fetch(p.cells, block + ((j & side) << d["BLOCK_SHIFT"]) + (i & side)))
            first, count = head >> d["COUNT_BITS"], head & d["COUNT_MASK"]
            c = j * nx + i
            assert count == grid.count[c]
            got = [int(fetch(p.indices, first + m)) for m in range(count)]
            assert got == grid.index[grid.offset[c]:grid.offset[c] + count].tolist()
            lines = [t.polyline[e & d["SEGMENT_MASK"]] for e in got if e < d["MARKER"]]
            styled = any(t.kind[q] == d["LINE"] and (t.dash[q, 0] > 0 or t.cap[q] != d["CAP_ROUND"]) for q in lines)
            assert (head >> d["STYLED_SHIFT"]) & 1 == styled
            # Covered: one marker alone, so an area covers the cell whole (it has no edges there).
            covered = count == 1 and got[0] >= d["MARKER"]
            assert (head >> d["COVERED_SHIFT"]) & 1 == covered


def test_list_entries_decode_to_segments_and_markers(packed):
    sc, p, d = packed
    entries = sc.grid.index.astype(np.int64)
    marker = (entries & d["MARKER"]) != 0
    assert marker.any() == (sc.table.kind != contract.LINE).any()
    segment = entries[~marker] & d["SEGMENT_MASK"]
    assert segment.max() < len(sc.table)
    area = (entries[marker] >> d["MARKER_SHIFT"]) & d["MARKER_POLYLINE_MASK"]
    assert (sc.table.kind[area] != d["LINE"]).all()
    winding = ((entries[marker] & d["WINDING_MASK"]).astype(np.int8)).astype(int)
    assert np.abs(winding).max(initial=0) <= 4
    edge = sc.table.kind[sc.table.polyline[segment]] != d["LINE"]
    lens = ((entries[~marker] >> d["LENS_SHIFT"]) & 3) - 1
    assert set(lens[edge].tolist()) <= {-1, 0, 1} and (lens[~edge] == -1).all()
    assert ((entries[~marker][~edge] & d["LEFT_BIT"]) == 0).all()


def test_segments_decode_to_the_table(packed):
    sc, p, d = packed
    t = sc.table
    for k in range(len(t)):
        a = fetch(p.segments, d["SEGMENT_TEXELS"] * k)
        b = fetch(p.segments, d["SEGMENT_TEXELS"] * k + 1)
        anchor = np.array([b[2] & d["ANCHOR_MASK"], b[2] >> d["ANCHOR_BITS"]])
        corner = p.origin + anchor * p.cell_size
        ends = a.view(np.float32).astype(np.float64)
        assert np.allclose(ends[:2] + corner, t.p1[k], atol=1e-5) and np.allclose(ends[2:] + corner, t.p2[k], atol=1e-5)
        alpha = np.array([b[0] & 0xFFFF, b[0] >> 16], dtype=np.uint16).view(np.int16)
        assert np.array_equal(alpha, t.alpha[k])
        assert b[1] >> d["FLAG_BITS"] == t.polyline[k] and b[1] & d["FLAG_MASK"] == t.flags[k]
        assert np.float32(b[3:4].view(np.float32)[0]) == np.float32(t.s0[k])
    angle = t.alpha.astype(np.float64) * (np.pi / 2 / d["ANGLE_STEPS"])
    assert np.abs(angle).max() <= np.pi / 2


def test_styles_decode_to_the_table(packed):
    sc, p, d = packed
    t = sc.table
    for q in range(len(t.color)):
        texel = lambda which: fetch(p.styles, d["STYLE_TEXELS"] * q + d[which])
        assert np.allclose(texel("STYLE_LINE"), t.color[q]) and np.allclose(texel("STYLE_BORDER"), t.border[q])
        assert np.allclose(texel("STYLE_RINGS"), t.rings[q]) and np.allclose(texel("STYLE_DASH"), t.dash[q])
        phase, cap, kind, surface = texel("STYLE_REST")
        assert np.isclose(phase, t.dash_phase[q]) and (cap, kind, surface) == (t.cap[q], t.kind[q], t.surface[q])
    assert {d["CAP_ROUND"], d["CAP_BUTT"], d["CAP_SQUARE"]} >= set(t.cap.tolist())


def test_surface_octaves_are_the_references():
    """The shader's octave expressions come from aerotrace.method.surfaces.OCTAVES, value for value."""
    from aerotrace.method import surfaces
    d = packing.shader_defines()
    for name, code in (("ASPHALT", surfaces.ASPHALT), ("CONCRETE", surfaces.CONCRETE), ("GRASS", surfaces.GRASS)):
        expected = [f"octave(pos, {w!r}, {a!r}, fp, {s})" for w, a, s in surfaces.OCTAVES[code]]
        assert d[f"{name}_OCTAVES"] == "(" + " + ".join(expected) + ")"


def test_every_generated_define_is_used_by_a_shader():
    """Each #define the renderer writes (the layouts and codes, the far
    field's constants, the scene's and the variants' switches) is read by
    some shader's code, comments aside: a define no shader uses is a fact
    kept twice for nothing."""
    from importlib import resources
    import re
    from aerotrace.gpu import footprint
    from aerotrace.gpu import programs
    sc = build.from_map(mapfile.from_dict(MAPS["filled"], "filled"), cell_size=1.5)
    p = packing.pack_scene(sc.table, sc.grid)
    written = {**packing.shader_defines(), **footprint.shader_defines(), **programs.scene_defines(sc.table, p),
               **programs.variant_defines()}
    folder = resources.files("aerotrace.shaders")
    code = " ".join(re.sub(r"//[^\n]*", "", f.read_text(encoding="utf-8")) for f in folder.iterdir()
                    if f.name.endswith((".frag", ".vert", ".glsl")))
    unused = [name for name in written if not re.search(rf"\b{name}\b", code)]
    assert not unused


def test_every_pass_is_an_entry_file_over_the_trace_library():
    """contract.PASSES names exactly the shaders that include trace.glsl, each
    with one main() of its own, and the library has none."""
    from importlib import resources
    from aerotrace.gpu import programs
    folder = resources.files("aerotrace.shaders")
    over_trace = {f.name for f in folder.iterdir() if f.name.endswith(".frag")
                  and '#include "trace.glsl"' in f.read_text(encoding="utf-8")}
    assert over_trace == set(contract.PASSES)
    for name in contract.PASSES:
        assert programs.shader_source(name).count("void main()") == 1
