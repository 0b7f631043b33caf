// A pixel's ray, its hit on the plane and its footprint (method.md, steps
// 1-2), and the picture finished from the plane's colour there.

uniform ivec2 eye_cell;        // the eye's cell (may lie outside the grid)
uniform vec3 eye_local;        // the eye relative to that cell's corner; z = height
uniform vec3 dir00;            // ray direction at the image's pixel corner (0, 0)
uniform vec3 ddx;              // its change per pixel to the right
uniform vec3 ddy;              // its change per pixel up
uniform vec2 tile_origin;      // this tile's lower-left pixel in the whole image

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
    float along;     // how much of the correction along the long side the traced share takes (finish)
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
    px.along = hits ? along_weight(px.jx, px.jy) : 0.0;
    px.listed = px.listed && px.far < 1.0;
#endif
    px.hits = hits && all(lessThan(abs(cell_f), vec2(1e6)));
    px.traced = px.hits && px.far < 1.0;
    return px;
}

// The visibility's transmittance to the hit point, exp(-3.912 d / V)
// (app/daylight.py): 1 in clear air, exactly, so the day's picture is unchanged.
float transmitted(Pixel px) {
    return exp(-extinction * length(vec2(px.dist, eye_local.z)));
}

// What of the day's light the hit point sends the eye: the ambient share
// times the transmittance (the trace passes scale what they add by it too).
float lit(Pixel px) {
    return ambient * transmitted(px);
}

// What the correction along the footprint's long side (finish) needs of a
// pixel's taps: their mean, the middle one, and the correction's weights;
// the base pass hands it to the trace passes (a frame without it: share 0).
struct Along {
    vec3 mean;       // the taps' mean over the ground
    float share;     // how much of the correction the traced colour takes
    vec3 here;       // the middle tap, at the hit point
    float damp;      // how much of the trace's detail gives way to the taps (their spread)
};

// Two values of 0-2 (a colour a surface brightens, a weight) as 16-bit
// fractions of 2 in one word, the first in the low half: within 1/65535 of
// them, far below an 8-bit step of any colour.
uint packed_pair(vec2 v) {
    uvec2 q = uvec2(round(clamp(v, 0.0, 2.0) * 32767.5));
    return q.x | (q.y << 16);
}

vec2 unpacked_pair(uint w) {
    return vec2(float(w & 0xFFFFu), float(w >> 16)) / 32767.5;
}

// An Along as the base pass hands it on (handoff.glsl base_along): four
// words, (mean.rg), (mean.b, share), (here.rg), (here.b, damp).
uvec4 packed_along(Along al) {
    return uvec4(packed_pair(al.mean.rg), packed_pair(vec2(al.mean.b, al.share)), packed_pair(al.here.rg),
                 packed_pair(vec2(al.here.b, al.damp)));
}

Along unpacked_along(uvec4 w) {
    vec2 mean_b = unpacked_pair(w.y), here_b = unpacked_pair(w.w);
    return Along(vec3(unpacked_pair(w.x), mean_b.x), mean_b.y, vec3(unpacked_pair(w.z), here_b.x), here_b.y);
}

// The traced colour corrected along the footprint's long side: what averaging
// along it changes, the taps' mean minus the middle one, added to the trace.
// The pyramid's texels are wider than the trace's filter, so a tap may see a
// line the trace does not (one beside the hit point) and the difference then
// draws a ghost of it darker or brighter than anything there; the result is
// held between the trace and the taps' mean, where the footprint's average
// lies, so it never shows a colour neither of them has.  Lines whose filter
// the trace cuts to part of the footprint across them (seen: that part,
// shade.glsl trace_filter) it draws at more than their share, as if the part
// were the whole: their detail counts for that part alone, and the taps'
// mean for the rest (taken in from the start of the correction's ramp,
// SEEN_GATE).  Without a correction (share and damp 0) the trace's colour
// exactly.
vec3 along_corrected(vec3 trace, Along al, float seen) {
    float kept = 1.0 - min(1.0, SEEN_GATE * al.share) * (1.0 - seen);   // of the detail, by seen
    float damp = 1.0 - kept * (1.0 - al.damp);
    vec3 t = trace + al.share * (al.mean - al.here) - damp * (trace - al.here);
    return clamp(t, min(trace, al.mean), max(trace, al.mean));
}

// The picture from the plane's colour at a pixel: the far field blended in
// and the averaging along the footprint's long side, the sky above the horizon.
// keep: the traced colour's weight in the picture; along: its correction
// (the trace passes add theirs with both).
vec3 finish(Pixel px, vec3 colour, vec3 ground, float seen, out float keep, out Along along) {
    keep = 1.0;
    along = Along(ground, 0.0, ground, 0.0);
#if FAR_FIELD
#if FAR_TAPS
    // The far field's share; and for the traced share, what averaging along the
    // footprint's long side changes (along_corrected): the trace resolves the
    // footprint's short side, but its lists reach only 2 aa_margin along the
    // long one, so lines crossing a long footprint come out sampled, not
    // averaged.  The pyramid at the same filter width gives the mean along the
    // long axis and the value at the hit point; their difference carries the
    // averaging over to the trace.  Lines along the axis do not change along
    // it: the difference is zero there, and they keep the trace's sharpness.
    // Where the pyramid itself varies along the axis (lines across it, finer
    // than its texels can hold, so the difference misses them), the trace's
    // own detail gives way to the mean, by the taps' spread.  Over bare ground
    // every tap is the ground, and the picture is the trace's exactly, as in a
    // variant without the taps.
    float width, spread;
    vec3 here;
    vec3 mean = far_mean(px.pos, px.jx, px.jy, ground, px.far > 0.0 || px.along > 0.0, px.far > 0.0, px.dist,
                         width, here, spread);
    // As the trace passes read it back from the base pass, in every pass alike.
    float damp = px.along * clamp(spread / ALIAS_SPREAD, 0.0, 1.0);
    along = unpacked_along(packed_along(Along(mean, px.along, here, damp)));
    colour = mix(along_corrected(colour, along, seen), mean, px.far);
#else
    // Pixels whose taps can reach no listed cell (app/gpu/visibility.py): the ground.
    colour = mix(colour, ground, px.far);
#endif
    keep = 1.0 - px.far;
#endif
    if (show_grid && px.listed) colour = mix(colour, grid_color.rgb, grid_color.a * grid_lines(px.p0, px.jx, px.jy));
    return mix(sky, lit(px) * colour + (1.0 - transmitted(px)) * sky, px.ground);
}
