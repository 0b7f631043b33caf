// Shading a cell's list: each segment smoothed into its curve (method.glsl)
// and its coverage at the pixel, the groups of a polyline or an area laid in
// draw order over the ground (method.md, steps 3-4).

const float SQRT2 = 1.41421356;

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
#if TRACE_CURVED
vec2 circles(Segment s, Chord f) { return reference_circles(s.alpha, f.h); }
vec3 offset_at(vec2 c, float h, float x) { return curve_offset(c, h, x); }
float length_to(vec2 c, float h, float x) { return arc_length(c, h, x); }
float bulge_of(vec2 c, float h) { return bulge(c, h); }
vec3 closest_point(vec2 c, float h, vec2 q, float reach) { return closest_on_curve(c, h, q, reach); }
#else
vec2 circles(Segment s, Chord f) { return vec2(0.0); }
vec3 offset_at(vec2 c, float h, float x) { return vec3(0.0); }
float length_to(vec2 c, float h, float x) { return x + h; }
float bulge_of(vec2 c, float h) { return 0.0; }
vec3 closest_point(vec2 c, float h, vec2 q, float reach) { return vec3(clamp(q.x, -h, h), 0.0, 0.0); }
#endif

// What one segment says about the pixel: the distance that decides its
// coverage, the footprint across the line there, and the factor of its caps
// and dashes.  A polyline takes the segment nearest the pixel, so rings
// (double lines) and dashes stay continuous through its vertices.
struct Hit {
    float dist;
    vec2 f;          // the footprint's profile across the line (footprint_profile)
    float factor;
    float seen;      // of the footprint at a free end within the filter, the share its filter holds
};

const float FAR = 1e30;

// Paper mode, (25): cp = pr1 and (pr2 or pr3).  For a plain line of half-width
// w that is pr1 and min(|p0 - p1|, |p0 - p2|, w') < w, so the segment's
// distance is that minimum inside its interpolation region and FAR outside;
// a dashed line is cut where the foot point's arc length is off.
Hit paper_hit(Segment s, vec2 p0, Style st) {
    Hit hit = Hit(FAR, vec2(1.0, 0.0), 1.0, 1.0);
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

// The trace's filter of a profile: cut at the lists' fringe (cut_filter).
// A footprint longer than that across a line is seen through its middle
// alone, and the line drawn at more than its share where it lies there: the
// cut's mass tells the correction along the long side how much of the
// traced detail to keep (pixel.glsl along_corrected).  Made for a group's
// nearest segment alone (lay), not for every segment a list holds.
vec4 trace_filter(vec2 f) {
    return cut_filter(f, fringe);
}

// Distance from q to the segment from a to b (chord frame).
float to_piece(vec2 q, vec2 a, vec2 b) {
    vec2 d = b - a;
    return length(q - a - d * clamp(dot(q - a, d) / dot(d, d), 0.0, 1.0));
}

// Smooth mode: the true distance to the curve piece (its ends round, so joins
// have no notch) and the footprint across it; butt and square caps cut free
// ends at the end point or the outer radius beyond it, and dashes are box
// filtered along the curve, both into the factor.  reach_fringe: how far
// beyond a band the pixel's filter reaches (pixel_fringe).
Hit smooth_hit(Segment s, vec2 p0, Style st, vec2 jx, vec2 jy, float reach_fringe) {
    Hit hit = Hit(FAR, vec2(1.0, 0.0), 1.0, 1.0);
    Chord f = chord_of(s);
    vec2 q = to_chord(f, p0 - f.mid);
    vec2 c = circles(s, f);
    float w = max(st.rings.y, st.rings.w);                   // outer radius
    float reach = bulge_of(c, f.h) + (w + reach_fringe) * (st.cap == CAP_SQUARE ? SQRT2 : 1.0);   // as domains.reach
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
        vec4 g_t = trace_filter(footprint_profile(jxc, jyc, out_dir));
        float cut = filter_below(limit - dot(q - end, out_dir), g_t);
        hit.factor *= cut;
        if (cut > 0.0 && cut < 1.0) hit.seen = min(hit.seen, g_t.w);    // the end within the filter
    }
#endif
    hit.dist = dist;
    hit.f = footprint_profile(jxc, jyc, across);
#if TRACE_STYLED
    if (st.dash.x > 0.0) {
        float fw_s = max(footprint(jxc, jyc, tangent), 1e-6);
        hit.factor *= dash_coverage(s.s0 + length_to(c, f.h, near.x) + st.phase, st.dash, fw_s);
    }
#endif
    return hit;
}

// How far beyond a band a pixel's filter reaches: half its widest profile's
// support (across any direction at most |jx| + |jy|), at most the lists'
// fringe.  A segment farther covers nothing there, so near
// the eye a wider list costs a block no more than its loads.
float pixel_fringe(vec2 jx, vec2 jy) {
    return min(fringe, 0.5 * (length(jx) + length(jy)));
}

// What the loop over a cell's list gathers for the polyline (or area) at hand.
struct Group {
    int polyline;    // -1: none yet
    Style st;
    Hit best;        // a line's nearest segment; an area's nearest edge (dist, f)
    vec2 across;     // an area's: the unit vector from its nearest edge towards the pixel (0: no edge)
    int winding;     // an area's winding number at the pixel
};

// The last area laid, where nothing has been laid over it since: the colour
// under it, its paint and cover, and its nearest edge's normal into it (0:
// none), so that the next area shares with it the part of the pixel their
// edges leave them (overlap) instead of the product.
struct Under {
    vec3 below;
    vec3 paint;
    float cover;
    vec2 normal;
};

Group start_group(int polyline) {
    Group g;
    g.polyline = polyline;
    g.st = load_style(polyline);
    g.best = Hit(FAR, vec2(1.0, 0.0), 0.0, 1.0);
    g.across = vec2(0.0);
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
            g.best.f = footprint_profile(to_chord(f, jx), to_chord(f, jy), d.yz);
            g.across = d.y * f.u + d.z * f.n;
        }
    }
}

// Lay a group over what is below it: an area's fill (with its surface
// variation), or a line's border then line, each with the coverage of its
// ring at the nearest segment's distance.  An area laid right over another
// shares the pixel with it as their edges say (overlap o): the last one left
// c = mix(below, A, a), and paint B with cover b then gives
// c - below (b - o) - A o + B b, which is mix(c, B, b) where o = a b.
// unseen gathers what each group's
// filter decides (a line's coverage, an area edge's partial cover) times the
// part of the footprint its filter misses (1 less the cut's mass), and that
// weight (shade_domain's seen).
vec3 lay(vec3 colour, Group g, vec4 factors, inout vec2 unseen, inout Under under) {
    if (g.polyline < 0) return colour;
    Style st = g.st;
    if (st.kind != LINE) {
        bool inside = inside_fill(g.winding, st.kind);
        vec4 edge = trace_filter(g.best.f);
        float cover = paper_mode ? float(inside) : fill_coverage(inside, g.best.dist, edge);
        unseen += vec2(1.0 - edge.w, 1.0) * 2.0 * min(cover, 1.0 - cover) * st.line.a;
        float b = cover * st.line.a;
        if (b <= 0.0) return colour;
        vec3 paint = st.line.rgb * factors[st.surface];
        vec2 normal = inside ? g.across : -g.across;
        float o = overlap(under.cover, b, dot(under.normal, normal));
        vec3 laid = colour - under.below * (b - o) - under.paint * o + paint * b;
        under = Under((laid - b * paint) / max(1.0 - b, 1e-6), paint, b, normal);
        return laid;
    }
    Hit hit = g.best;
    vec4 across = trace_filter(hit.f);
    vec2 cover;
    if (paper_mode) {
        cover = vec2(hit.dist >= st.rings.z && hit.dist < st.rings.w,
                     hit.dist >= st.rings.x && hit.dist < st.rings.y);
    } else {
        cover = vec2(ring_coverage(hit.dist, st.rings.zw, across), ring_coverage(hit.dist, st.rings.xy, across));
    }
    cover *= hit.factor;
    unseen += vec2(1.0 - min(hit.seen, across.w), 1.0) * max(cover.x * st.border.a, cover.y * st.line.a);
    colour = mix(colour, st.border.rgb, cover.x * st.border.a);
    colour = mix(colour, st.line.rgb, cover.y * st.line.a);
    if (max(cover.x * st.border.a, cover.y * st.line.a) > 0.0) under = Under(colour, vec3(0.0), 0.0, vec2(0.0));
    return colour;
}

// The entries a pixel's cell lists: how many, and where the first is.
int list_range(ivec2 cell, bool listed, bool traced, out int first) {
    bool curved;
    uint head = list_head(cell, curved);
    first = int(head >> COUNT_BITS);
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
    return count;
}

// How much of the footprint the trace's filters hold, over what they drew
// (pixel.glsl along_corrected): 1 less the weighted mean of what they miss
// (lay's unseen), a first faint line (weights under SEEN_WEIGHT) moving it
// only in part, so the correction changes smoothly where a line enters the
// filter; 1 without lines.
const float SEEN_WEIGHT = 0.02;

// Draw-order compositing over the cell's list, from the ground colour up.
// `listed` is false for pixels off the grid: their list is empty, so a SIMD
// rasterizer running them alongside others never enters the loop for them.
// pos is p0 from the grid's origin (for surface variations, at pos + grid_origin); traced is false
// where the pixel misses the plane or the far field replaces the trace.  seen: as SEEN_WEIGHT says.
vec3 shade_domain(ivec2 cell, bool listed, bool traced, vec3 colour, vec2 p0, vec2 pos, vec2 jx, vec2 jy,
                  out int tested, out float seen) {
    int first;
    int count = list_range(cell, listed, traced, first);
    // One group (a polyline, or an area from its marker) per outer trip, its
    // entries in the inner loop: a SIMD rasterizer runs every branch of a
    // loop body, so laying a group and loading its style happen once a group,
    // not once an entry.  Both loops test at their end, and each entry's
    // successor is loaded before the test: a loop runs its body while any
    // pixel of the block stays in it, so a test at the top costs one body
    // more than the trip count (llvmpipe), a test at the end none.
    vec4 factors = area_factors(pos + grid_origin, jx, jy);
    float reach_fringe = pixel_fringe(jx, jy);
    vec2 unseen = vec2(0.0);
    Under under = Under(colour, vec3(0.0), 0.0, vec2(0.0));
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
                    Hit hit = smooth_hit(s, p0, g.st, jx, jy, reach_fringe);
#endif
                    if (hit.dist < g.best.dist) g.best = hit;
                }
                more = next_entry(first, ++m, count, cell, g.polyline, entry, s);
            }
        } while (more);
        colour = lay(colour, g, factors, unseen, under);
    } while (m < count);
    tested = count;
    seen = 1.0 - unseen.x / (unseen.y + SEEN_WEIGHT);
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
    return max(band_coverage(border.x, 0.75 * fx, box_filter(fx)), band_coverage(border.y, 0.75 * fy, box_filter(fy)));
}
