// Filled areas: winding numbers in a cell (app/method/winding.py, the same
// conventions), and the procedural variation of a surface (app/method/surfaces.py).
// The codes are #defines from app/contract.py, the octaves and slab sizes
// from app/gpu/packing.py's shader_defines: written once, in Python.

// ---------------------------------------------------------------- winding
// In an edge's chord frame q = (x, y): left of (or on) the chord is y >= 0.

// +1 between the chord and a curve bulging to its right, -1 between the chord
// and a curve bulging to its left: W_curve = W_chord + the lenses.  y is the
// curve's offset Y at q.x.
int lens(vec2 q, float y, float h) {
    if (abs(q.x) >= h) return 0;
    return int(y < q.y && q.y < 0.0) - int(q.y >= 0.0 && q.y < y);
}

// Distance from q to an edge's curve for its anti-aliased border, to first
// order: |q.y - Y| / sqrt(1 + Y'^2) over the piece (exact for a straight edge;
// off by about curvature x distance^2 / 2, nothing within a footprint of the
// edge), the distance to the nearer end beyond it.  ys = (Y, Y') at q.x
// clamped to the piece.  Returns (distance, unit vector across, chord frame).
vec3 edge_distance(vec2 q, vec2 ys, float h) {
    if (abs(q.x) > h) {
        vec2 d = q - vec2(sign(q.x) * h, 0.0);
        float len = length(d);
        return vec3(len, len > 1e-7 ? d / len : vec2(0.0, 1.0));
    }
    float norm = sqrt(1.0 + ys.y * ys.y);
    float off = q.y - ys.x;
    return vec3(abs(off) / norm, (off < 0.0 ? -1.0 : 1.0) * vec2(-ys.y, 1.0) / norm);
}

float cross2(vec2 a, vec2 b) {
    return a.x * b.y - a.y * b.x;
}

// Change of the chord polygon's winding number along the path r -> p due to
// the edge a -> b: p_left is p's side of the chord, r_left r's (stored by
// app/scene/domains.py, so a reference point near an edge cannot be misjudged).
int path_crossing(vec2 r, bool r_left, vec2 p, bool p_left, vec2 a, vec2 b) {
    vec2 d = p - r;
    bool a_left = cross2(d, a - r) >= 0.0, b_left = cross2(d, b - r) >= 0.0;
    return (p_left != r_left && a_left != b_left) ? int(p_left) - int(r_left) : 0;
}

// fill_rule: FILL_EVENODD, or else nonzero (app/scene/segments.py).
bool inside_fill(int winding, int fill_rule) {
    return fill_rule == FILL_EVENODD ? (winding & 1) != 0 : winding != 0;
}

// Coverage of the filled side at distance dist from the nearest edge, for a
// footprint filtered by g across that edge (as band_coverage).
float fill_coverage(bool inside, float dist, vec4 g) {
    return filter_below(inside ? dist : -dist, g);
}

// The part of a pixel two areas share, of their covers a and b, by their
// nearest edges' normals into them (facing: the normals' dot product).  Two
// half-planes with parallel edges under one filter share exactly max(0, a +
// b - 1) when they face apart (areas beside each other, or overlapping
// across an edge) and min(a, b) when they face the same way (one inside the
// other): laid one over the other as if independent (a b), two areas that
// meet at an edge leave a seam of what lies under them along it, at any
// distance.  Edges that cross share about a b; between, by the angle
// (PARALLEL_FROM: the cosine from which the edges count as parallel;
// app/method/coverage.py overlap).
float overlap(float a, float b, float facing) {
    float parallel = facing < 0.0 ? max(0.0, a + b - 1.0) : min(a, b);
    return mix(a * b, parallel, smoothstep(PARALLEL_FROM, 1.0, abs(facing)));
}

// ---------------------------------------------------------------- surfaces
// Concrete slabs of SLAB metres, joints JOINT wide darkening by JOINT_DARKEN.

// Value noise on an integer lattice hashed with 32-bit integer arithmetic,
// which numpy reproduces bit for bit.

uint lattice_hash(ivec2 c) {
    uint h = uint(c.x) * 0x27d4eb2du ^ uint(c.y) * 0x165667b1u;
    h ^= h >> 15;
    h *= 0x2c1b3c6du;
    h ^= h >> 12;
    h *= 0x297a2d39u;
    h ^= h >> 15;
    return h;
}

float lattice_value(ivec2 c) {
    return float(lattice_hash(c) >> 8) * (1.0 / 16777216.0);
}

float value_noise(vec2 x) {
    vec2 i = floor(x);
    vec2 f = x - i;
    vec2 u = f * f * (3.0 - 2.0 * f);
    ivec2 c = ivec2(i);
    float a = lattice_value(c), b = lattice_value(c + ivec2(1, 0));
    float d = lattice_value(c + ivec2(0, 1)), e = lattice_value(c + ivec2(1, 1));
    return mix(mix(a, b, u.x), mix(d, e, u.x), u.y);
}

// One octave of wavelength `wave` metres, zero-mean, faded out as the pixel's
// footprint grows past half the wavelength (then it averages to 0 anyway).
// FOOTPRINT_FLOOR (a variant's #define, visibility.Rect's floor): every pixel
// of the pass has a footprint at least that long, so an octave no longer than
// it is 0 at every pixel, and compiles away (a SIMD rasterizer would run it).
float octave(vec2 pos, float wave, float amplitude, float fp, int seed) {
    if (wave <= FOOTPRINT_FLOOR) return 0.0;
    float fade = clamp(2.0 - 2.0 * fp / wave, 0.0, 1.0);
    return fade == 0.0 ? 0.0 : amplitude * fade * (2.0 * value_noise(pos / wave + vec2(float(seed) * 17.0, 0.0)) - 1.0);
}

// Concrete's slab joints at pos, box filtered over the footprint.
float slab_joints(vec2 pos, vec2 jx, vec2 jy) {
    vec2 to_joint = abs(pos - SLAB * floor(pos / SLAB + 0.5));
    vec2 fw = vec2(abs(jx.x) + abs(jy.x), abs(jx.y) + abs(jy.y)) + 1e-6;
    return max(band_coverage(to_joint.x, 0.5 * JOINT, box_filter(fw.x)),
               band_coverage(to_joint.y, 0.5 * JOINT, box_filter(fw.y)));
}

// Brightness factors at pos (map metres) for a footprint
// of fp metres, one per surface code (plain, asphalt, concrete, grass);
// concrete adds slab joints, box filtered.  The octaves of each surface are
// app/method/surfaces.py OCTAVES, as expressions.  A pixel's list computes them once
// for all its areas: a SIMD rasterizer would run every surface's branch for
// each area otherwise.
vec4 surface_factors(vec2 pos, vec2 jx, vec2 jy) {
    float fp = max(length(jx), length(jy));
    vec4 f;
    f[SURFACE_PLAIN] = 1.0;
    f[SURFACE_ASPHALT] = 1.0 + ASPHALT_OCTAVES;
    f[SURFACE_CONCRETE] = 1.0 + (CONCRETE_OCTAVES - JOINT_DARKEN * slab_joints(pos, jx, jy));
    f[SURFACE_GRASS] = 1.0 + GRASS_OCTAVES;
    return f;
}

// surface_factors for the surfaces the scene's areas use (AREA_SURFACES, a
// bit per surface code, programs.scene_defines); the others stay 1, and a
// constant choice compiles to the octaves of the used ones alone.
float area_factor(vec4 factors, int code) {
    return (AREA_SURFACES & (1 << code)) != 0 ? factors[code] : 1.0;
}

vec4 area_factors(vec2 pos, vec2 jx, vec2 jy) {
    vec4 all_ = surface_factors(pos, jx, jy), f;
    f[SURFACE_PLAIN] = area_factor(all_, SURFACE_PLAIN);
    f[SURFACE_ASPHALT] = area_factor(all_, SURFACE_ASPHALT);
    f[SURFACE_CONCRETE] = area_factor(all_, SURFACE_CONCRETE);
    f[SURFACE_GRASS] = area_factor(all_, SURFACE_GRASS);
    return f;
}

// The factor of one surface (a constant code compiles to its branch alone).
float surface_variation(int surface, vec2 pos, vec2 jx, vec2 jy) {
    return surface_factors(pos, jx, jy)[surface];
}
