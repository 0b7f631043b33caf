#version 330 core
// Reverse tracing of a vector texture smoothed by spherical interpolation:
// one ray per pixel, its hit on the plane z = 0, the domain of the hit point,
// and the few segments that domain lists (method.md, steps 1-4).
//
// Texture layouts (written by app/gpu.py, pack_scene; a row-wrapped array puts
// item k at texel (k % width, k / width)):
//   cells    RG32UI   texel c = j * nx + i: (offset, count) into indices (list2)
//   indices  R32UI    segment numbers, ascending (= draw order) within a cell
//   segments RGBA32UI two texels per segment k:
//            2k     float bits of p1.x, p1.y, p2.x, p2.y, metres from the
//                   lower-left corner of the segment's anchor cell
//            2k+1   float bits of the normal angles at p1 and p2 (radians),
//                   polyline << 2 | free-end flags (1: p1, 2: p2),
//                   anchor cell number c
//   styles   RGBA32F  two texels per polyline p:
//            2p     linear RGB colour, alpha
//            2p+1   half-width w (metres), cap (0 round, 1 butt, 2 square), 0, 0
// Coordinates reach the shader relative to a cell corner (the eye's, the
// anchor's), never as raw map coordinates, so float32 keeps them exact far
// from the map's origin.

#include "method.glsl"

uniform usampler2D cells;
uniform usampler2D indices;
uniform usampler2D segments;
uniform sampler2D styles;

uniform ivec2 grid_shape;      // (nx, ny)
uniform float cell_size;
uniform float aa_margin;       // metres of fringe the grid allows beyond a band
uniform ivec2 eye_cell;        // the eye's cell (may lie outside the grid)
uniform vec3 eye_local;        // the eye relative to that cell's corner; z = height
uniform vec3 dir00;            // ray direction at the image's pixel corner (0, 0)
uniform vec3 ddx;              // its change per pixel to the right
uniform vec3 ddy;              // its change per pixel up
uniform vec2 tile_origin;      // this tile's lower-left pixel in the whole image
uniform int mode;              // 0 smooth, 1 paper
uniform vec3 background;
uniform vec3 sky;
uniform bool show_grid;
uniform vec4 grid_color;

out vec4 frag;   // linear RGB; alpha = number of segments tested

const float SQRT2 = 1.41421356;

ivec2 texel(int k, int width) {
    return ivec2(k % width, k / width);
}

struct Segment {
    vec2 p1, p2, v1, v2;
    int polyline;
    int flags;
};

Segment load_segment(int k, ivec2 cell) {
    int width = textureSize(segments, 0).x;
    uvec4 a = texelFetch(segments, texel(2 * k, width), 0);
    uvec4 b = texelFetch(segments, texel(2 * k + 1, width), 0);
    int anchor = int(b.w);
    vec2 shift = vec2(ivec2(anchor % grid_shape.x, anchor / grid_shape.x) - cell) * cell_size;
    float t1 = uintBitsToFloat(b.x), t2 = uintBitsToFloat(b.y);
    Segment s;
    s.p1 = uintBitsToFloat(a.xy) + shift;
    s.p2 = uintBitsToFloat(a.zw) + shift;
    s.v1 = vec2(cos(t1), sin(t1));
    s.v2 = vec2(cos(t2), sin(t2));
    s.polyline = int(b.z >> 2u);
    s.flags = int(b.z & 3u);
    return s;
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

// Paper mode, (25): cp = pr1 and (pr2 or pr3), binary.
float paper_coverage(Segment s, vec2 p0, float w) {
    if (!interpolation_region(p0, s.p1, s.p2)) return 0.0;   // pr1 (9)
    if (end_disks(p0, s.p1, s.p2, w)) return 1.0;             // pr2 (10)
    Chord f = chord_of(s);
    vec2 q = to_chord(f, p0 - f.mid);                        // foot point at x = q.x (15)-(16)
    vec2 c = reference_circles(f.u, f.n, f.h, s.v1, s.v2);
    float w_guide = abs(q.y - curve_offset(c, f.h, q.x).x);  // (24), along the guide line (17)
    return w_guide < w ? 1.0 : 0.0;                          // pr3
}

// Distance from q to the segment from a to b (chord frame).
float to_piece(vec2 q, vec2 a, vec2 b) {
    vec2 d = b - a;
    return length(q - a - d * clamp(dot(q - a, d) / dot(d, d), 0.0, 1.0));
}

// Smooth mode: true distance to the curve piece (its ends round, so joins have
// no notch), box-filtered over the pixel's footprint; butt and square caps
// cut free ends at, or w beyond, the end point.
float smooth_coverage(Segment s, vec2 p0, float w, int cap, vec2 jx, vec2 jy) {
    Chord f = chord_of(s);
    vec2 q = to_chord(f, p0 - f.mid);
    vec2 c = reference_circles(f.u, f.n, f.h, s.v1, s.v2);
    float reach = bulge(c, f.h) + (w + aa_margin) * (cap == 2 ? SQRT2 : 1.0);   // as app.domains.reach
    if (length(vec2(max(abs(q.x) - f.h, 0.0), q.y)) > reach) return 0.0;
    vec2 jxc = to_chord(f, jx), jyc = to_chord(f, jy);

    vec2 near = closest_on_curve(c, f.h, q);
    float dist = length(q - near);
    vec2 across = dist > 1e-7 ? (q - near) / dist
                              : normalize(vec2(-curve_offset(c, f.h, near.x).y, 1.0));
    float clip = 1.0;
    if (cap != 0) {
        for (int e = 0; e < 2; ++e) {
            if ((s.flags & (1 << e)) == 0) continue;
            float side = e == 0 ? -1.0 : 1.0;
            vec2 end = vec2(side * f.h, 0.0);
            vec2 out_dir = side * normalize(vec2(1.0, curve_offset(c, f.h, end.x).y));
            float limit = cap == 2 ? w : 0.0;
            if (cap == 2) {
                float d_ext = to_piece(q, end, end + w * out_dir);
                if (d_ext < dist) {
                    dist = d_ext;
                    across = vec2(-out_dir.y, out_dir.x);
                }
            }
            float fw_t = clamp(footprint(jxc, jyc, out_dir), 1e-6, 2.0 * aa_margin);
            clip *= clamp(0.5 - (dot(q - end, out_dir) - limit) / fw_t, 0.0, 1.0);
        }
    }
    float fw = clamp(footprint(jxc, jyc, across), 1e-6, 2.0 * aa_margin);
    return band_coverage(dist, w, fw) * clip;
}

// Draw-order compositing: each polyline's coverage is the largest over its
// segments in this cell (their union), laid over what is below it.
vec3 shade_domain(ivec2 cell, vec2 p0, vec2 jx, vec2 jy, out int tested) {
    uvec2 list = texelFetch(cells, texel(cell.y * grid_shape.x + cell.x, textureSize(cells, 0).x), 0).xy;
    int index_width = textureSize(indices, 0).x;
    int style_width = textureSize(styles, 0).x;
    vec3 colour = background;
    int current = -1;
    float cover = 0.0;
    vec4 paint = vec4(0.0);
    float w = 0.0;
    int cap = 0;
    for (int m = 0; m < int(list.y); ++m) {
        int k = int(texelFetch(indices, texel(int(list.x) + m, index_width), 0).x);
        Segment s = load_segment(k, cell);
        if (s.polyline != current) {
            colour = mix(colour, paint.rgb, cover * paint.a);
            current = s.polyline;
            cover = 0.0;
            paint = texelFetch(styles, texel(2 * current, style_width), 0);
            vec4 st = texelFetch(styles, texel(2 * current + 1, style_width), 0);
            w = st.x;
            cap = int(st.y);
        }
        float cov = mode == 1 ? paper_coverage(s, p0, w) : smooth_coverage(s, p0, w, cap, jx, jy);
        cover = max(cover, cov);
    }
    tested = int(list.y);
    return mix(colour, paint.rgb, cover * paint.a);
}

// Domain borders drawn about 1.5 pixels wide (Fig. 1, and the viewer's grid view).
float grid_lines(vec2 p0, vec2 jx, vec2 jy) {
    vec2 border = min(p0, vec2(cell_size) - p0);
    float fx = abs(jx.x) + abs(jy.x), fy = abs(jx.y) + abs(jy.y);
    return max(band_coverage(border.x, 0.75 * fx, fx), band_coverage(border.y, 0.75 * fy, fy));
}

void main() {
    vec2 pixel = tile_origin + gl_FragCoord.xy;
    vec3 v = dir00 + pixel.x * ddx + pixel.y * ddy;          // the ray (3) through this pixel
    float t0 = plane_hit(eye_local.z, v);                     // (4)-(5)
    // Part of the pixel below the horizon (smooth) or all or nothing (paper).
    float spread = max(abs(ddx.z) + abs(ddy.z), 1e-12);
    float ground = mode == 1 ? float(v.z < 0.0) : clamp(0.5 - v.z / spread, 0.0, 1.0);
    vec3 colour = background;
    int tested = 0;
    if (t0 > 0.0) {
        vec2 rel = eye_local.xy + v.xy * t0;                  // p0 from the eye's cell corner
        vec2 steps = floor(rel / cell_size);
        vec2 cell_f = vec2(eye_cell) + steps;                 // list1: the domain of p0
        if (all(greaterThanEqual(cell_f, vec2(0.0))) && all(lessThan(cell_f, vec2(grid_shape)))) {
            ivec2 cell = ivec2(cell_f);
            vec2 p0 = rel - steps * cell_size;                // p0 from its own cell's corner
            vec2 jx = hit_step(v, ddx, t0), jy = hit_step(v, ddy, t0);
            colour = shade_domain(cell, p0, jx, jy, tested);
            if (show_grid) colour = mix(colour, grid_color.rgb, grid_color.a * grid_lines(p0, jx, jy));
        }
    }
    frag = vec4(mix(sky, colour, ground), float(tested));
}
