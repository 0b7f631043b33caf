#version 330 core
// Reverse tracing of a vector texture smoothed by spherical interpolation:
// one ray per pixel, its hit on the plane z = 0, the domain of the hit point,
// and the few segments that domain lists (method.md, steps 1-4).
//
// Texture layouts (written by app/gpu/packing.py, pack_scene; every constant
// named in capitals below is a #define from its shader_defines, so the
// layouts, list-entry bits and codes are written once, in Python).  Every array is
// row-wrapped at a power-of-two width, 1 << shift texels (a uniform per
// texture), so item k sits at texel (k & mask, k >> shift): shifts, not
// integer division, which a SIMD software rasterizer pays for lane by lane.
//   blocks   R32UI    the grid in blocks of 4 x 4 cells (1 << BLOCK_SHIFT a
//                    side), block b = by * nbx + bx: the first of its 16
//                    texels in `cells`, | CURVED_BLOCK where a cell of it
//                    lists a curved segment (its trace variant has the
//                    curve's code), or EMPTY_BLOCK
//   cells    R32UI    per non-empty block, its cells row by row:
//                    offset << COUNT_BITS | styled << STYLED_SHIFT
//                    | covered << COVERED_SHIFT | count into indices (list2);
//                    styled: the cell lists a line with dashes or caps (its
//                    trace variant has their code); covered: its list is one
//                    fill marker, an area covering it whole (the cover pass); a
//                    count of LONG_LIST: the list's length is the entry at
//                    offset and its entries follow it (scenes with LONG_LISTS)
//   indices  R32UI    list2 entries in draw order (app/scene/domains.py): a segment
//                    number (SEGMENT_MASK, bits 0-27; for an area's edge,
//                    LEFT_BIT 30: the cell's reference point r is left of its
//                    chord, bits 28-29 from LENS_SHIFT: lens(r) + 1), or a
//                    fill marker (MARKER, bit 31; the area's polyline in bits
//                    8-30 from MARKER_SHIFT, its winding number at r, int8,
//                    in WINDING_MASK) ahead of that area's edges
//   segments RGBA32UI SEGMENT_TEXELS = 2 texels per segment k:
//            2k     float bits of p1.x, p1.y, p2.x, p2.y, metres from the
//                   lower-left corner of the segment's anchor cell
//            2k+1   the normals' angles alpha1 | alpha2 << 16 (int16, from
//                   the chord normal, ANGLE_STEPS = 90 degrees),
//                   polyline << FLAG_BITS | free-end flags (START_IS_END,
//                   END_IS_END), anchor cell i | j << ANCHOR_BITS, float
//                   bits of the arc length at p1
//   styles   RGBA32F  STYLE_TEXELS = 5 texels per polyline p (in draw order):
//            STYLE_LINE    line colour, linear RGB and alpha
//            STYLE_BORDER  border colour, linear RGB and alpha (0: no border)
//            STYLE_RINGS   rings: the line is r0 <= |d| < r1, the border b0 <= |d| < b1
//            STYLE_DASH    dash pattern on, off, on, off (metres; all 0: solid)
//            STYLE_REST    dash phase, cap (CAP_ROUND, CAP_BUTT, CAP_SQUARE),
//                          kind (LINE, FILL_EVENODD, else nonzero), surface
//                          (SURFACE_*, fill.glsl)
//   farfield RGBA8 sRGB, mipmapped (FAR_FIELD variants only): the pyramid
//                    of average colour, far_texel metres per texel from the
//                    grid's origin (app/gpu/farfield.py)
// Coordinates reach the shader relative to a cell corner (the eye's, the
// anchor's), never as raw map coordinates, so float32 keeps them exact far
// from the map's origin.

#include "method.glsl"
#include "fill.glsl"

uniform usampler2D cells;
uniform usampler2D indices;
uniform usampler2D segments;
uniform sampler2D styles;

uniform ivec2 grid_shape;      // (nx, ny)
uniform float cell_size;
uniform float aa_margin;       // metres of fringe the grid allows beyond a band
uniform float fringe;          // metres a footprint reaches beyond a band, at most: aa_margin for a
                               // pixel (its coverage filters at most 2 aa_margin, what the lists
                               // allow), half a texel's diagonal for the far field's bake
uniform ivec2 eye_cell;        // the eye's cell (may lie outside the grid)
uniform vec3 eye_local;        // the eye relative to that cell's corner; z = height
uniform vec3 dir00;            // ray direction at the image's pixel corner (0, 0)
uniform vec3 ddx;              // its change per pixel to the right
uniform vec3 ddy;              // its change per pixel up
uniform vec2 tile_origin;      // this tile's lower-left pixel in the whole image
uniform vec3 background;
uniform vec3 sky;
uniform vec4 grid_color;
uniform vec2 ref_point;        // the cells' reference point, metres from a cell's corner
uniform vec2 grid_origin;      // the grid's origin in map metres: surfaces are patterned in map coordinates,
                               // so the ground stays put whatever grid a map gets

layout(location = 0) out vec4 frag;   // linear RGB; alpha = number of segments tested

// Compile-time variants (app/gpu/programs.py defines PAPER_MODE, SHOW_GRID, BRUTE_FORCE,
// FAR_FIELD, FAR_TAPS, FAR_TIER, BAKE, PASS, TRACE_STYLED and TRACE_CURVED before this file, and the scene's
// GROUND_SURFACE and AREA_SURFACES), so neither a GPU nor a software rasterizer pays for what
// a variant does not use.
const bool paper_mode = PAPER_MODE == 1;
const bool show_grid = SHOW_GRID == 1;

const float SQRT2 = 1.41421356;

uniform usampler2D blocks;
uniform int blocks_per_row;    // nbx
uniform int shift_blocks, shift_cells, shift_indices, shift_segments, shift_styles;
uniform int segment_count;     // for the brute-force baseline: segments line_start ..
uniform int line_start;        // segment_count - 1 (the lines, after the areas' edges)

ivec2 texel(int k, int shift) {
    return ivec2(k & ((1 << shift) - 1), k >> shift);
}

struct Segment {
    vec2 p1, p2;
    vec2 alpha;      // normal angles from the chord normal, radians
    float s0;        // arc length along the polyline at p1
    int polyline;
    int flags;
};

Segment load_segment(int k, ivec2 cell) {
    uvec4 a = texelFetch(segments, texel(SEGMENT_TEXELS * k, shift_segments), 0);
    uvec4 b = texelFetch(segments, texel(SEGMENT_TEXELS * k + 1, shift_segments), 0);
    ivec2 anchor = ivec2(b.z & ANCHOR_MASK, b.z >> ANCHOR_BITS);
    vec2 shift = vec2(anchor - cell) * cell_size;
    Segment s;
    s.p1 = uintBitsToFloat(a.xy) + shift;
    s.p2 = uintBitsToFloat(a.zw) + shift;
    // Sign-extend the two int16 angles.
    s.alpha = vec2(float((int(b.x) << 16) >> 16), float(int(b.x) >> 16)) * (1.57079632679 / ANGLE_STEPS);
    s.polyline = int(b.y >> FLAG_BITS);
    s.flags = int(b.y & FLAG_MASK);
    s.s0 = uintBitsToFloat(b.w);
    return s;
}

struct Style {
    vec4 line, border;
    vec4 rings;
    vec4 dash;
    float phase;
    int cap;
    int kind;        // LINE, or the fill rule
    int surface;
};

Style load_style(int p) {
    Style st;
    int first = STYLE_TEXELS * p;
    st.line = texelFetch(styles, texel(first + STYLE_LINE, shift_styles), 0);
    st.border = texelFetch(styles, texel(first + STYLE_BORDER, shift_styles), 0);
    st.rings = texelFetch(styles, texel(first + STYLE_RINGS, shift_styles), 0);
    st.dash = texelFetch(styles, texel(first + STYLE_DASH, shift_styles), 0);
    vec4 rest = texelFetch(styles, texel(first + STYLE_REST, shift_styles), 0);
    st.phase = rest.x;
    st.cap = int(rest.y);
    st.kind = int(rest.z);
    st.surface = int(rest.w);
    return st;
}

// The chord frame of a segment: origin p12 (6), axes u (along) and n (left).
struct Chord {
    vec2 mid, u, n;
    float h;
};

Chord chord_of(Segment s) {
    vec2 d = s.p2 - s.p1;
    float len = length(d);
    Chord f;
    f.mid = 0.5 * (s.p1 + s.p2);
    f.u = d / len;
    f.n = vec2(-f.u.y, f.u.x);
    f.h = 0.5 * len;
    return f;
}

vec2 to_chord(Chord f, vec2 v) {
    return vec2(dot(v, f.u), dot(v, f.n));
}

// The curve in the chord frame (method.glsl), or in a straight variant
// (TRACE_CURVED 0: blocks whose segments all have the chord's normals) the
// chord itself, written out: no compiler folds the curve's code away from
// zero angles (0 * x is not 0 for every float x), and a SIMD rasterizer
// would run all of it.
vec2 circles(Segment s, Chord f) {
#if TRACE_CURVED
    return reference_circles(s.alpha, f.h);
#else
    return vec2(0.0);
#endif
}

vec3 offset_at(vec2 c, float h, float x) {
#if TRACE_CURVED
    return curve_offset(c, h, x);
#else
    return vec3(0.0);
#endif
}

float length_to(vec2 c, float h, float x) {
#if TRACE_CURVED
    return arc_length(c, h, x);
#else
    return x + h;
#endif
}

float bulge_of(vec2 c, float h) {
#if TRACE_CURVED
    return bulge(c, h);
#else
    return 0.0;
#endif
}

vec3 closest_point(vec2 c, float h, vec2 q, float reach) {
#if TRACE_CURVED
    return closest_on_curve(c, h, q, reach);
#else
    return vec3(clamp(q.x, -h, h), 0.0, 0.0);
#endif
}

// What one segment says about the pixel: the distance that decides its
// coverage, the footprint across the line there, and the factor of its caps
// and dashes.  A polyline takes the segment nearest the pixel, so rings
// (double lines) and dashes stay continuous through its vertices.
struct Hit {
    float dist;
    float fw;
    float factor;
};

const float FAR = 1e30;

// Paper mode, (25): cp = pr1 and (pr2 or pr3).  For a plain line of half-width
// w that is pr1 and min(|p0 - p1|, |p0 - p2|, w') < w, so the segment's
// distance is that minimum inside its interpolation region and FAR outside;
// a dashed line is cut where the foot point's arc length is off.
Hit paper_hit(Segment s, vec2 p0, Style st) {
    Hit hit = Hit(FAR, 1.0, 1.0);
    if (!interpolation_region(p0, s.p1, s.p2)) return hit;   // pr1 (2), (6)-(9)
    Chord f = chord_of(s);
    vec2 q = to_chord(f, p0 - f.mid);                        // foot point at x = q.x (15)-(16)
    vec2 c = circles(s, f);
    float w_guide = abs(q.y - offset_at(c, f.h, q.x).x);  // (24), along the guide line (17)
    hit.dist = min(min(length(p0 - s.p1), length(p0 - s.p2)), w_guide);   // pr2 (10), pr3
#if TRACE_STYLED
    if (st.dash.x > 0.0) {
        float period = dot(st.dash, vec4(1.0));
        float m = mod(s.s0 + length_to(c, f.h, q.x) + st.phase, period);
        hit.factor = float(m < st.dash.x || (m >= st.dash.x + st.dash.y && m < period - st.dash.w));
    }
#endif
    return hit;
}

// Distance from q to the segment from a to b (chord frame).
float to_piece(vec2 q, vec2 a, vec2 b) {
    vec2 d = b - a;
    return length(q - a - d * clamp(dot(q - a, d) / dot(d, d), 0.0, 1.0));
}

// Smooth mode: the true distance to the curve piece (its ends round, so joins
// have no notch) and the footprint across it; butt and square caps cut free
// ends at the end point or the outer radius beyond it, and dashes are box
// filtered along the curve, both into the factor.
Hit smooth_hit(Segment s, vec2 p0, Style st, vec2 jx, vec2 jy) {
    Hit hit = Hit(FAR, 1.0, 1.0);
    Chord f = chord_of(s);
    vec2 q = to_chord(f, p0 - f.mid);
    vec2 c = circles(s, f);
    float w = max(st.rings.y, st.rings.w);                   // outer radius
    float reach = bulge_of(c, f.h) + (w + fringe) * (st.cap == CAP_SQUARE ? SQRT2 : 1.0);   // as domains.reach
    if (length(vec2(max(abs(q.x) - f.h, 0.0), q.y)) > reach) return hit;
    vec2 jxc = to_chord(f, jx), jyc = to_chord(f, jy);

    vec3 closest = closest_point(c, f.h, q, reach);
    vec2 near = closest.xy;
    float dist = length(q - near);
    vec2 tangent = normalize(vec2(1.0, closest.z));
    vec2 across = dist > 1e-7 ? (q - near) / dist : vec2(-tangent.y, tangent.x);
#if TRACE_STYLED
    // Butt and square caps at the free ends: a loop over the ends that need
    // one, so a block of segments without any runs its body once, masked.
    int ends = st.cap != CAP_ROUND ? s.flags : 0;
    for (int e = 0; (ends >> e) != 0; ++e) {
        if ((ends & (e == 0 ? START_IS_END : END_IS_END)) == 0) continue;
        float side = e == 0 ? -1.0 : 1.0;
        vec2 end = vec2(side * f.h, 0.0);
        vec2 out_dir = side * normalize(vec2(1.0, offset_at(c, f.h, end.x).y));
        float limit = st.cap == CAP_BUTT ? 0.0 : w;          // a butt cap cuts at the end point
        if (st.cap == CAP_SQUARE) {
            float d_ext = to_piece(q, end, end + w * out_dir);
            if (d_ext < dist) {
                dist = d_ext;
                across = vec2(-out_dir.y, out_dir.x);
            }
        }
        float fw_t = clamp(footprint(jxc, jyc, out_dir), 1e-6, 2.0 * fringe);
        hit.factor *= clamp(0.5 - (dot(q - end, out_dir) - limit) / fw_t, 0.0, 1.0);
    }
#endif
    hit.dist = dist;
    hit.fw = clamp(footprint(jxc, jyc, across), 1e-6, 2.0 * fringe);
#if TRACE_STYLED
    if (st.dash.x > 0.0) {
        float fw_s = max(footprint(jxc, jyc, tangent), 1e-6);
        hit.factor *= dash_coverage(s.s0 + length_to(c, f.h, near.x) + st.phase, st.dash, fw_s);
    }
#endif
    return hit;
}

// What the loop over a cell's list gathers for the polyline (or area) at hand.
struct Group {
    int polyline;    // -1: none yet
    Style st;
    Hit best;        // a line's nearest segment; an area's nearest edge (dist, fw)
    int winding;     // an area's winding number at the pixel
};

Group start_group(int polyline) {
    Group g;
    g.polyline = polyline;
    g.st = load_style(polyline);
    g.best = Hit(FAR, 1.0, 0.0);
    g.winding = 0;
    return g;
}

// An area's edge seen from the pixel: its crossings of the path from the
// cell's reference point (chord, then lens), and its distance for the
// anti-aliased edge (one evaluation of the curve serves both).
void fill_edge(inout Group g, Segment s, uint entry, vec2 p0, vec2 jx, vec2 jy) {
    Chord f = chord_of(s);
    vec2 q = to_chord(f, p0 - f.mid);
    vec2 c = circles(s, f);
    bool r_left = (entry & LEFT_BIT) != 0u;
    int r_lens = int((entry >> LENS_SHIFT) & 3u) - 1;
    vec2 ys = offset_at(c, f.h, clamp(q.x, -f.h, f.h)).xy;
    g.winding += path_crossing(ref_point, r_left, p0, q.y >= 0.0, s.p1, s.p2) + lens(q, ys.x, f.h) - r_lens;
    if (!paper_mode) {
        vec3 d = edge_distance(q, ys, f.h);
        if (d.x < g.best.dist) {
            g.best.dist = d.x;
            g.best.fw = clamp(footprint(to_chord(f, jx), to_chord(f, jy), d.yz), 1e-6, 2.0 * fringe);
        }
    }
}

// Lay a group over what is below it: an area's fill (with its surface
// variation), or a line's border then line, each with the coverage of its
// ring at the nearest segment's distance.
vec3 lay(vec3 colour, Group g, vec4 factors) {
    if (g.polyline < 0) return colour;
    Style st = g.st;
    if (st.kind != LINE) {
        bool inside = inside_fill(g.winding, st.kind);
        float cover = paper_mode ? float(inside) : fill_coverage(inside, g.best.dist, g.best.fw);
        return mix(colour, st.line.rgb * factors[st.surface], cover * st.line.a);
    }
    Hit hit = g.best;
    vec2 cover;
    if (paper_mode) {
        cover = vec2(hit.dist >= st.rings.z && hit.dist < st.rings.w,
                     hit.dist >= st.rings.x && hit.dist < st.rings.y);
    } else {
        cover = vec2(ring_coverage(hit.dist, st.rings.zw, hit.fw), ring_coverage(hit.dist, st.rings.xy, hit.fw));
    }
    cover *= hit.factor;
    colour = mix(colour, st.border.rgb, cover.x * st.border.a);
    return mix(colour, st.line.rgb, cover.y * st.line.a);
}

// A cell's list2 head: the offset << COUNT_BITS | styled << STYLED_SHIFT |
// covered << COVERED_SHIFT | count texel (0: nothing listed); curved: its
// block lists a curved segment.
uint list_head(ivec2 cell, out bool curved) {
    const int in_block = (1 << BLOCK_SHIFT) - 1;
    uint block = texelFetch(blocks, texel((cell.y >> BLOCK_SHIFT) * blocks_per_row + (cell.x >> BLOCK_SHIFT),
                                          shift_blocks), 0).x;
    curved = block != EMPTY_BLOCK && (block & CURVED_BLOCK) != 0u;
    return block == EMPTY_BLOCK ? 0u
         : texelFetch(cells, texel(int(block & ~CURVED_BLOCK) + ((cell.y & in_block) << BLOCK_SHIFT)
                                   + (cell.x & in_block), shift_cells), 0).x;
}

// Entry m of a list from its first (the brute-force baseline: every line segment).
uint list_entry(int first, int m) {
#if BRUTE_FORCE
    return uint(line_start + m);
#else
    return texelFetch(indices, texel(first + m, shift_indices), 0).x;
#endif
}

// The segment an entry names (0 for a fill marker, whose bits name none).
int entry_segment(uint entry) {
    return entry >= MARKER ? 0 : int(entry & SEGMENT_MASK);
}

// Entry m of a list of count and its segment, loaded ahead of the loop's
// test: true while it continues the group of `polyline`.
bool next_entry(int first, int m, int count, ivec2 cell, int polyline, inout uint entry, inout Segment s) {
    entry = list_entry(first, max(min(m, count - 1), 0));
    s = load_segment(entry_segment(entry), cell);
    return m < count && entry < MARKER && s.polyline == polyline;
}

// Draw-order compositing over the cell's list, from the ground colour up.
// `listed` is false for pixels off the grid: their list is empty, so a SIMD
// rasterizer running them alongside others never enters the loop for them.
// pos is p0 from the grid's origin (for surface variations, at pos + grid_origin); traced is false
// where the pixel misses the plane or the far field replaces the trace.
vec3 shade_domain(ivec2 cell, bool listed, bool traced, vec3 colour, vec2 p0, vec2 pos, vec2 jx, vec2 jy,
                  out int tested) {
    bool curved;
    uint head = list_head(cell, curved);
    int first = int(head >> COUNT_BITS);
    int count = listed ? int(head & COUNT_MASK) : 0;
#if LONG_LISTS
    // A continued list: its length first, then its entries (packing.list_indices).
    if (count == LONG_LIST) {
        count = int(list_entry(first, 0));
        first += 1;
    }
#endif
#if BRUTE_FORCE
    // The baseline without the method's classification: every segment at
    // every pixel that sees the plane (lines only: areas need the grid).
    first = 0;
    count = traced ? segment_count - line_start : 0;
#endif
    // One group (a polyline, or an area from its marker) per outer trip, its
    // entries in the inner loop: a SIMD rasterizer runs every branch of a
    // loop body, so laying a group and loading its style happen once a group,
    // not once an entry.  Both loops test at their end, and each entry's
    // successor is loaded before the test: a loop runs its body while any
    // pixel of the block stays in it, so a test at the top costs one body
    // more than the trip count (llvmpipe), a test at the end none.
    vec4 factors = area_factors(pos + grid_origin, jx, jy);
    int m = 0;
    uint entry = list_entry(first, 0);
    Segment s = load_segment(entry_segment(entry), cell);
    if (count > 0) do {
        bool marker = entry >= MARKER;
        Group g = start_group(marker ? int((entry >> MARKER_SHIFT) & MARKER_POLYLINE_MASK) : s.polyline);
        g.winding = marker ? (int(entry & WINDING_MASK) << 24) >> 24 : 0;     // sign-extend the int8
        // An area's edges follow its marker (none where it covers the whole cell).
        bool more = true;
        if (marker) more = next_entry(first, ++m, count, cell, g.polyline, entry, s);
        do {
            if (more) {
                if (g.st.kind != LINE) {
                    fill_edge(g, s, entry, p0, jx, jy);
                } else {
#if PAPER_MODE   // (GLSL ES allows no ?: of structures)
                    Hit hit = paper_hit(s, p0, g.st);
#else
                    Hit hit = smooth_hit(s, p0, g.st, jx, jy);
#endif
                    if (hit.dist < g.best.dist) g.best = hit;
                }
                more = next_entry(first, ++m, count, cell, g.polyline, entry, s);
            }
        } while (more);
        colour = lay(colour, g, factors);
    } while (m < count);
    tested = count;
    return colour;
}

// The ground under the lines: the background with its surface variation (a
// pixel whose centre misses the plane, at the horizon, shows its mean).
vec3 ground_colour(bool traced, vec2 pos, vec2 jx, vec2 jy) {
    // The ground's surface is a constant of the scene's variants (GROUND_SURFACE),
    // so only its branch of surface_variation is compiled: a SIMD rasterizer
    // runs every branch of a runtime choice.
    return background * (traced ? surface_variation(GROUND_SURFACE, pos + grid_origin, jx, jy) : 1.0);
}

// Domain borders drawn about 1.5 pixels wide (Fig. 1, and the viewer's grid view).
float grid_lines(vec2 p0, vec2 jx, vec2 jy) {
    vec2 border = min(p0, vec2(cell_size) - p0);
    float fx = abs(jx.x) + abs(jy.x), fy = abs(jx.y) + abs(jy.y);
    return max(band_coverage(border.x, 0.75 * fx, fx), band_coverage(border.y, 0.75 * fy, fy));
}

#if FAR_FIELD
// The far field in two tiers (app/gpu/farfield.py): the coarse pyramid over
// the whole map, its level 0 the pyramid's level far_coarse; and the fine
// levels below it, in a window that wraps (repeat) over the map and holds the
// blocks a frame needs; far_resident says which blocks' fine levels may be
// read there (their own and their neighbours' baked), the rest read the coarse.
uniform sampler2D farfield;
uniform sampler2D farfine;
uniform sampler2D far_resident;
uniform float far_texel;       // metres per texel of the pyramid's level 0
uniform vec2 far_extent;       // metres the pyramid covers from the grid's origin
uniform float far_scale;       // the picture's pixel side over a traced sample's (--samples)
uniform float far_coarse;      // the level of the coarse pyramid's level 0
uniform float far_fine;        // levels below this come from the fine window where resident (0: none)
uniform float far_block;       // metres per side of a block of the fine window (far_resident's texel)
uniform vec2 far_window;       // metres the fine window spans before it repeats

// The far field works along the footprint's axes: the longer of jx and jy
// (major) and the two sides' lengths.  `dist` is the hit point's distance
// from the point below the eye: the footprint, a first-order estimate,
// outgrows it only next to the horizon, where it would reach behind the
// eye; its long side is kept within dist there (the pixel's true footprint
// never reaches behind the eye), so every tap stays in front of it
// (app/gpu/visibility.py relies on this to leave out the taps of a frame that
// cannot reach the map).
struct Axes {
    vec2 major;
    float long_side, short_side;
};

Axes axes_of(vec2 jx, vec2 jy, float dist) {
    float lx = length(jx), ly = length(jy);
    Axes a;
    float shrink = min(1.0, dist / max(max(lx, ly), 1e-30));
    a.major = (lx > ly ? jx : jy) * shrink;
    a.long_side = max(lx, ly) * shrink;
    a.short_side = min(min(lx, ly), a.long_side);
    return a;
}

// Whether the span pos +- half_span lies off the pyramid (all of it empty).
bool off_map(vec2 pos, vec2 half_span) {
    return any(lessThan(pos + half_span, vec2(0.0))) || any(greaterThanEqual(pos - half_span, far_extent));
}

// The pyramid at level lod (trilinear) from the fine window or the coarse
// pyramid: colour premultiplied by coverage, and coverage (nothing off the map).
bool on_map(vec2 x) {
    return all(greaterThanEqual(x, vec2(0.0))) && all(lessThan(x, far_extent));
}

vec4 fine_tap(vec2 x, float lod) {
    return on_map(x) ? textureLod(farfine, x / far_window, lod) : vec4(0.0);
}

vec4 coarse_tap(vec2 x, float lod) {
    return on_map(x) ? textureLod(farfield, x / far_extent, lod - far_coarse) : vec4(0.0);
}

// What the taps along the long axis gather, in their order.
struct Taps {
    vec4 sum;        // premultiplied colour and coverage
    vec2 range;      // of their luminance over the ground
    float travel;    // the luminance's path from tap to tap
    float last;
    vec3 here;       // the middle tap over the ground
};

void add_tap(inout Taps t, vec4 tap, int k, int taps, vec3 ground) {
    vec3 c = tap.rgb + (1.0 - tap.a) * ground;
    float y = dot(c, LUMINANCE);
    t.range = vec2(min(t.range.x, y), max(t.range.y, y));
    t.travel += k > 0 ? abs(y - t.last) : 0.0;
    t.last = y;
    if (2 * k + 1 == taps) t.here = c;
    t.sum += tap;
}

// The level of a filter of `width` metres, FAR_LOD_BIAS below the level whose
// texel is that wide (aerotrace.gpu.footprint: a level's texels are box averages
// under a bilinear tent as wide again, and the pixel still resolves some lines);
// and whether the taps about pos read it from the fine window: below far_fine,
// where pos's block is resident (a frame's blocks are baked with their
// neighbours, and a pixel's taps lie within one block of its hit point).
float far_lod(vec2 pos, float width, out bool fine) {
    float lod = log2(width / far_texel) + FAR_LOD_BIAS;
#if FAR_TIER == 0
    ivec2 block = clamp(ivec2(pos / far_block), ivec2(0), textureSize(far_resident, 0) - 1);
    fine = lod < far_fine && texelFetch(far_resident, block, 0).r > 0.5;
#else
    fine = FAR_TIER == 1;
#endif
    return lod;
}

// The footprint's average colour: an odd number of taps along its long
// axis, each filtered at the short side or the taps' spacing, whichever is
// wider (anisotropic filtering by hand, the same on every driver), over the
// pixel's ground where the pyramid's coverage leaves it (app/gpu/farfield.py).
// `width` is that filter's, `here` the middle tap's colour, at the hit point,
// `spread` how much their luminance swings back and forth beyond its range
// (lines across the axis, repeated; 0 for a ramp or a step).  No taps where
// the far field takes nothing or all of them lie off the map: the loop then
// runs one masked body (llvmpipe runs a loop's body at least once, and
// tested at the end, as here, no more than its trip count).
vec3 far_mean(vec2 pos, vec2 jx, vec2 jy, vec3 ground, bool wanted, bool far_part, float dist, out float width,
              out vec3 here, out float spread) {
    Axes a = axes_of(jx, jy, dist);
    // Taps closer than a base texel would add nothing the texture's own
    // bilinear filter does not.
    int taps = int(clamp(ceil(a.long_side / max(a.short_side, far_texel)), 1.0,
                         float(far_part ? FAR_MAX_TAPS : ALONG_MAX_TAPS))) | 1;
    width = max(a.short_side, a.long_side / float(taps));
    here = ground;
    spread = 0.0;
    if (!wanted || off_map(pos, 0.5 * abs(a.major))) return ground;
    // The taps summed premultiplied, the ground laid under their mean coverage
    // once: over bare ground every sum is 0 and the mean the ground exactly.
    Taps t = Taps(vec4(0.0), vec2(1e30, -1e30), 0.0, 0.0, ground);
    bool fine;
    float lod = far_lod(pos, width, fine);
    vec2 first = pos - a.major * (0.5 - 0.5 / float(taps)), step = a.major / float(taps);
    int k = 0;
#if FAR_TIER == 1
    do add_tap(t, fine_tap(first + float(k) * step, lod), k, taps, ground); while (++k < taps);
#elif FAR_TIER == 2
    do add_tap(t, coarse_tap(first + float(k) * step, lod), k, taps, ground); while (++k < taps);
#else
    // Either tier, by the pixel: each tier's taps in a loop of their own, so a
    // block of pixels that all read one tier runs the other's body once,
    // masked, not once a tap (a SIMD rasterizer fetches both sides of a
    // choice; a rectangle whose pixels all read one tier compiles that one
    // alone: FAR_TIER, app/gpu/visibility.py).
    int fine_taps = fine ? taps : 0, coarse_taps = fine ? 0 : taps;
    do {
        if (k < fine_taps) add_tap(t, fine_tap(first + float(k) * step, lod), k, taps, ground);
    } while (++k < fine_taps);
    k = 0;
    do {
        if (k < coarse_taps) add_tap(t, coarse_tap(first + float(k) * step, lod), k, taps, ground);
    } while (++k < coarse_taps);
#endif
    here = t.here;
    spread = t.travel - (t.range.y - t.range.x);
    return t.sum.rgb / float(taps) + (1.0 - t.sum.a / float(taps)) * ground;
}

// How much of the far field a pixel takes, by its footprint's short side:
// none up to FAR_FROM aa_margin (the trace's coverage resolves it), all
// from FAR_ALL aa_margin on (aerotrace.gpu.footprint, weights).  Supersampled
// (far_scale N), the picture's pixel decides, not the sample: its N x N
// samples then average to it, each filtered at its own footprint.
float far_weight(vec2 jx, vec2 jy) {
    return clamp((far_scale * min(length(jx), length(jy)) / aa_margin - FAR_FROM) / (FAR_ALL - FAR_FROM), 0.0, 1.0);
}

// How much of the correction along the footprint's long side (finish) a
// traced pixel takes, by that side: none up to ALONG_FROM aa_margin (the
// lists cover the footprint), all from ALONG_ALL aa_margin on.
float along_weight(vec2 jx, vec2 jy) {
    return clamp((far_scale * max(length(jx), length(jy)) / aa_margin - ALONG_FROM) / (ALONG_ALL - ALONG_FROM),
                 0.0, 1.0);
}
#endif

#if BAKE
// The pyramid's bake: one sample per pixel on a regular grid of the plane,
// bake_shift samples per cell side (log2), footprint one sample spacing (and
// fringe half its diagonal: unclamped).  Out: the texel as the pyramid holds
// it (app/gpu/farfield.py), linear RGB premultiplied by coverage, and
// coverage: 1 where the texel's cell lists anything, else 0 (nothing).
uniform int bake_shift;

void main() {
    ivec2 sample_index = ivec2(tile_origin + gl_FragCoord.xy);
    ivec2 cell = sample_index >> bake_shift;
    float step = cell_size / float(1 << bake_shift);
    vec2 p0 = (vec2(sample_index - (cell << bake_shift)) + 0.5) * step;
    bool on_grid = all(greaterThanEqual(cell, ivec2(0))) && all(lessThan(cell, grid_shape));
    vec2 pos = vec2(cell) * cell_size + p0, jx = vec2(step, 0.0), jy = vec2(0.0, step);
    int tested;
    vec3 colour = shade_domain(clamp(cell, ivec2(0), grid_shape - 1), on_grid, on_grid,
                               ground_colour(on_grid, pos, jx, jy), p0, pos, jx, jy, tested);
    float listed = float(tested > 0);
    frag = vec4(colour * listed, listed);
}
#else
// What a pixel's ray gives, before any list is walked.
struct Pixel {
    float ground;    // the part of the pixel below the horizon (smooth), or 0 / 1 (paper)
    ivec2 cell;      // list1: the domain of p0, clamped to the grid
    bool listed;     // p0 on the grid (and, with the far field, not all far field)
    bool hits;       // the ray meets the plane (within a million cells of the grid)
    bool traced;     // it does, and the far field does not take all
    vec2 p0;         // the hit point from its cell's corner
    vec2 pos;        // the hit point from the grid's origin
    vec2 jx, jy;     // its footprint: steps per pixel right and up
    float far;       // how much the far field takes (0 without it)
    float along;     // how much of the correction along the long side the traced part takes (finish)
    float dist;      // the hit point's distance from the point below the eye
};

Pixel pixel_of(vec2 pixel) {
    Pixel px;
    vec3 v = dir00 + pixel.x * ddx + pixel.y * ddy;          // the ray (3) through this pixel
    float t0 = plane_hit(eye_local.z, v);                     // (4)-(5)
    // Part of the pixel below the horizon (smooth) or all or nothing (paper).
    float spread = max(abs(ddx.z) + abs(ddy.z), 1e-12);
    px.ground = paper_mode ? float(v.z < 0.0) : clamp(0.5 - v.z / spread, 0.0, 1.0);
    // Off the plane (t0 < 0) the hit point is meaningless; it is kept finite
    // and its list empty instead of branching around the work.
    bool hits = t0 > 0.0;
    float t = hits ? t0 : 0.0;
    vec2 rel = eye_local.xy + v.xy * t;                       // p0 from the eye's cell corner
    vec2 steps = floor(rel / cell_size);
    vec2 cell_f = vec2(eye_cell) + steps;                     // list1: the domain of p0
    px.listed = hits && all(greaterThanEqual(cell_f, vec2(0.0))) && all(lessThan(cell_f, vec2(grid_shape)));
#if BRUTE_FORCE
    px.cell = ivec2(clamp(cell_f, vec2(-1e6), vec2(1e6)));   // off the grid too
#else
    px.cell = ivec2(clamp(cell_f, vec2(0.0), vec2(grid_shape - 1)));
#endif
    px.p0 = rel - (vec2(px.cell) - vec2(eye_cell)) * cell_size;  // p0 from its own cell's corner
    px.jx = hits ? hit_step(v, ddx, t) : vec2(0.0);
    px.jy = hits ? hit_step(v, ddy, t) : vec2(0.0);
    px.pos = rel + vec2(eye_cell) * cell_size;                // p0 from the grid's origin
    px.dist = length(v.xy) * t;
    px.far = 0.0;
    px.along = 0.0;
#if FAR_FIELD
    // Where the far field takes all, the trace is skipped (its list left empty).
    px.far = hits ? far_weight(px.jx, px.jy) : 0.0;
    px.along = hits ? along_weight(px.jx, px.jy) * (1.0 - px.far) : 0.0;
    px.listed = px.listed && px.far < 1.0;
#endif
    px.hits = hits && all(lessThan(abs(cell_f), vec2(1e6)));
    px.traced = px.hits && px.far < 1.0;
    return px;
}

// The picture from the plane's colour at a pixel: the far field blended in
// and the averaging along the footprint's long side, the sky above the horizon.
vec3 finish(Pixel px, vec3 colour, vec3 ground, out float keep) {
    keep = 1.0;
#if FAR_FIELD
#if FAR_TAPS
    // The far field's share; and for the traced share, what averaging along the
    // footprint's long side changes: the trace resolves the footprint's short
    // side, but its lists reach only 2 aa_margin along the long one, so lines
    // crossing a long footprint come out sampled, not averaged.  The pyramid at
    // the same filter width gives the mean along the long axis and the value at
    // the hit point; their difference carries the averaging over to the trace.
    // Lines along the axis do not change along it: the difference is zero there,
    // and they keep the trace's sharpness.  Where the pyramid itself varies along
    // the axis (lines across it, finer than its texels can hold, so the
    // difference misses them), the trace's own detail gives way to the mean, by
    // the taps' spread.  Over bare ground every tap is the ground, and the
    // picture is the trace's exactly, as in a variant without the taps.  keep:
    // the trace's weight in the result (the trace passes add theirs with it).
    float width, spread;
    vec3 here;
    vec3 mean = far_mean(px.pos, px.jx, px.jy, ground, px.far > 0.0 || px.along > 0.0, px.far > 0.0, px.dist,
                         width, here, spread);
    vec3 trace = colour;
    colour = mix(colour, mean, px.far);
    keep = 1.0 - px.far;
    if (px.along > 0.0) {
        float damp = px.along * clamp(spread / ALIAS_SPREAD, 0.0, 1.0);
        colour += px.along * (mean - here) - damp * (trace - here);
        keep -= damp;
    }
#else
    // Pixels whose taps can reach no listed cell (app/gpu/visibility.py): the ground.
    colour = mix(colour, ground, px.far);
    keep = 1.0 - px.far;
#endif
#endif
    if (show_grid && px.listed) colour = mix(colour, grid_color.rgb, grid_color.a * grid_lines(px.p0, px.jx, px.jy));
    return mix(sky, colour, px.ground);
}

#if PASS == SINGLE_PASS
// One pass: every pixel walks its list.
void main() {
    Pixel px = pixel_of(tile_origin + gl_FragCoord.xy);
    int tested;
    vec3 ground = ground_colour(px.hits, px.pos, px.jx, px.jy);
    vec3 colour = shade_domain(px.cell, px.listed, px.traced, ground, px.p0, px.pos, px.jx, px.jy, tested);
    float keep;
    frag = vec4(finish(px, colour, ground, keep), float(tested));
}
#elif PASS == GROUND_PASS
// A frame in which no pixel can be traced (app/gpu/visibility.py: the camera
// sees none of the grid, or the far field takes all of what it sees): sky,
// ground and the far field in one pass, with neither lists nor passes after.
void main() {
    Pixel px = pixel_of(tile_origin + gl_FragCoord.xy);
    vec3 ground = ground_colour(px.hits, px.pos, px.jx, px.jy);
    float keep;
    frag = vec4(finish(px, ground, ground, keep), 0.0);
}
#elif PASS == BASE_PASS
// The base pass: the picture without lines (sky, ground, the far field), the
// ground colour and its weight in the picture for the trace passes, and the
// depth that routes the pixel to them: TRACE_DEPTH where its list holds
// anything, one more where it lists a dashed or capped line and two more
// where its block lists a curved segment (the trace variants with that
// code), 1 where the base pass is all.
layout(location = 1) out vec4 under;

void main() {
    Pixel px = pixel_of(tile_origin + gl_FragCoord.xy);
    vec3 ground = ground_colour(px.hits, px.pos, px.jx, px.jy);
    float keep;
    frag = vec4(finish(px, ground, ground, keep), 0.0);
    under = vec4(ground, px.ground * keep);
    bool curved;
    uint head = list_head(px.cell, curved);
    bool listed = px.listed && (head & COUNT_MASK) != 0u;
    // Cells with dashes or caps, and cells of blocks with curved segments, go
    // to the trace variants that have their code (passes.trace_depth); cells
    // one area covers whole to the cover pass.
    gl_FragDepth = !listed ? 1.0
                 : ((head >> COVERED_SHIFT) & 1u) != 0u ? COVER_DEPTH
                 : TRACE_DEPTH * float(1u + ((head >> STYLED_SHIFT) & 1u) + 2u * uint(curved));
}
#elif PASS == COVER_PASS
// The cover pass, over the cells whose list is one fill marker (an area that
// covers the cell whole): what shade_domain gives for that list, the area's
// fill over the ground at full coverage, without a list walked; added to the
// base pass's picture as a trace pass's.
uniform sampler2D base_under;

void main() {
    Pixel px = pixel_of(tile_origin + gl_FragCoord.xy);
    vec4 under = texelFetch(base_under, ivec2(gl_FragCoord.xy), 0);
    bool curved;
    uint marker = list_entry(int(list_head(px.cell, curved) >> COUNT_BITS), 0);
    int first = STYLE_TEXELS * int((marker >> MARKER_SHIFT) & MARKER_POLYLINE_MASK);
    vec4 line = texelFetch(styles, texel(first + STYLE_LINE, shift_styles), 0);
    int surface = int(texelFetch(styles, texel(first + STYLE_REST, shift_styles), 0).w);
    vec3 colour = mix(under.rgb, line.rgb * area_factors(px.pos + grid_origin, px.jx, px.jy)[surface], line.a);
    frag = vec4(under.a * (colour - under.rgb), 1.0);
}
#elif PASS == TRACE_PASS
// A trace pass, drawn at its depth with the depth test EQUAL, so only blocks
// with pixels routed to it run it.  It adds what the lines change to
// the base pass's picture, blended additively: the weight of the trace in
// the picture (finish's keep: the far field's share, the damped detail and
// the sky's taken off) times the traced colour minus the ground.
uniform sampler2D base_under;

void main() {
    Pixel px = pixel_of(tile_origin + gl_FragCoord.xy);
    vec4 under = texelFetch(base_under, ivec2(gl_FragCoord.xy), 0);
    int tested;
    vec3 colour = shade_domain(px.cell, px.listed, px.traced, under.rgb, px.p0, px.pos, px.jx, px.jy, tested);
    frag = vec4(under.a * (colour - under.rgb), float(tested));
}
#endif
#endif   // BAKE
