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

vec4 fine_at(vec2 x, float lod) {
    return on_map(x) ? textureLod(farfine, x / far_window, lod) : vec4(0.0);
}

vec4 coarse_at(vec2 x, float lod) {
    return on_map(x) ? textureLod(farfield, x / far_extent, lod - far_coarse) : vec4(0.0);
}

// A tap of the far field's share is a pair, `across` either side of x
// (far_mean: across the long axis, and along it between several taps): a
// level's texel under its bilinear tent peaks at 0.75 / its side, so one
// tap sharp enough for the lines a far pixel resolves draws a line finer
// than the pixel at up to twice its share; two finer taps side by side
// spread that peak across the footprint as the pixel's box does, and
// along it, between the taps' positions.  A lone tap's pair lies across
// alone: there is nothing to fill between (slanted, it cost the overhead
// view 13 % on llvmpipe and changed no benchmark camera).  The correction
// along the long side takes one (pairs 1: `across` is 0 there).  `fine`
// picks the tier; every call names a constant one, so each compiles to its
// own tier's fetches alone.
vec4 tap(vec2 x, vec2 across, int pairs, float lod, bool fine) {
    vec4 sum = vec4(0.0);
    int j = 0;
    do {
        vec2 at = x + (j == 0 ? across : -across);
        sum += fine ? fine_at(at, lod) : coarse_at(at, lod);
    } while (++j < pairs);
    return sum / float(pairs);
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

// The level of a filter of `width` metres, `bias` from the level whose texel
// is that wide (aerotrace.gpu.footprint FAR_LOD_BIAS, ALONG_LOD_BIAS: a level's
// texels are box averages under a bilinear tent as wide again, and the pixel
// still resolves some lines);
// and whether the taps about pos read it from the fine window: below far_fine,
// where pos's block is resident (a frame's blocks are baked with their
// neighbours, and a pixel's taps lie within one block of its hit point).
float far_lod(vec2 pos, float width, float bias, out bool fine) {
    float lod = log2(width / far_texel) + bias;
#if FAR_TIER == BOTH_TIERS
    ivec2 block = clamp(ivec2(pos / far_block), ivec2(0), textureSize(far_resident, 0) - 1);
    fine = lod < far_fine && texelFetch(far_resident, block, 0).r > 0.5;
#else
    fine = FAR_TIER == FINE_TIER;
#endif
    return lod;
}

// The footprint's average colour: an odd number of taps along its long
// axis, each filtered at the short side or the taps' spacing, whichever is
// wider (anisotropic filtering by hand, the same on every driver), each a
// pair across the axis (tap), over the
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
    float lod = far_lod(pos, width, far_part ? FAR_LOD_BIAS : ALONG_LOD_BIAS, fine);
    vec2 first = pos - a.major * (0.5 - 0.5 / float(taps)), step = a.major / float(taps);
    int pairs = far_part ? 2 : 1;
    vec2 across = far_part ? FAR_ACROSS * width * normalize(vec2(-a.major.y, a.major.x))
                               + (taps > 1 ? FAR_ALONG : 0.0) * step
                           : vec2(0.0);
    int k = 0;
#if FAR_TIER == FINE_TIER
    do add_tap(t, tap(first + float(k) * step, across, pairs, lod, true), k, taps, ground); while (++k < taps);
#elif FAR_TIER == COARSE_TIER
    do add_tap(t, tap(first + float(k) * step, across, pairs, lod, false), k, taps, ground); while (++k < taps);
#else
    // Either tier, by the pixel: each tier's taps in a loop of their own, so a
    // block of pixels that all read one tier runs the other's body once,
    // masked, not once a tap (a SIMD rasterizer fetches both sides of a
    // choice; a rectangle whose pixels all read one tier compiles that one
    // alone: FAR_TIER, app/gpu/visibility.py).
    int fine_taps = fine ? taps : 0, coarse_taps = fine ? 0 : taps;
    do {
        if (k < fine_taps) add_tap(t, tap(first + float(k) * step, across, pairs, lod, true), k, taps, ground);
    } while (++k < fine_taps);
    k = 0;
    do {
        if (k < coarse_taps) add_tap(t, tap(first + float(k) * step, across, pairs, lod, false), k, taps, ground);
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
