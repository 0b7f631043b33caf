// The method's geometry, function by function as in app/method/geometry.py
// (method.md, equations (2)-(25)).  All positions are in metres, relative to
// the corner of the domain that the pixel's hit point lies in.

// ---------------------------------------------------------------- Step 3
// (3)-(5): the ray p(t) = h + v t meets the plane r.n = 0, n = (0, 0, 1), at
// t0 = -h_z / v_z.  Returns t0, or -1 where the ray does not go down.
float plane_hit(float eye_z, vec3 v) {
    return v.z < 0.0 ? -eye_z / v.z : -1.0;
}

// d p0 / d pixel for one pixel axis: the ray direction moves by dv per pixel,
// so the hit point moves by t0 (dv - v dv_z / v_z).  Exact, unlike dFdx.
vec2 hit_step(vec3 v, vec3 dv, float t0) {
    return t0 * (dv.xy - v.xy * (dv.z / v.z));
}

// ---------------------------------------------------------------- Step 2
// (2), (6)-(9): pr1, p0 strictly between the planes f1 = 0 and f2 = 0.  At the
// midpoint p12, f1 = L^2/2 > 0 and f2 = -L^2/2 < 0, which fixes fe (7).
bool interpolation_region(vec2 p0, vec2 p1, vec2 p2) {
    vec2 d = p2 - p1;
    return dot(p0 - p1, d) > 0.0 && dot(p0 - p2, d) < 0.0;
}

// ---------------------------------------------------------------- Step 4
// (11)-(14): the reference circles as signed curvatures c1, c2 (see
// aerotrace.method.geometry.circle_curvatures).  With the normal v_k at angle alpha_k from
// the chord's normal n (v_k = cos(alpha_k) n + sin(alpha_k) u), solving (11)
// with (12) gives c_1 = sin(alpha_1) / h and c_2 = -sin(alpha_2) / h.
vec2 reference_circles(vec2 alpha, float h) {
    return vec2(sin(alpha.x), -sin(alpha.y)) / h;
}

// Offset along n of the minor arc of curvature c through (+-h, 0), at chord
// coordinate x: the closed form of the root choice (18)-(22).
float arc_offset(float c, float h, float x) {
    float q_end = sqrt(max(1.0 - c * c * h * h, 0.0));
    float q_x = sqrt(max(1.0 - c * c * x * x, 0.0));
    return c * (x * x - h * h) / (q_end + q_x);
}

float arc_slope(float c, float x) {
    return c * x / sqrt(max(1.0 - c * c * x * x, 1e-12));
}

float arc_bend(float c, float x) {
    float q = max(1.0 - c * c * x * x, 1e-12);
    return c / (q * sqrt(q));
}

// (23): Y(x) = (1 - t) y1(x) + t y2(x), t = x / 2h + 1/2, and its first two
// derivatives (for the closest point).  Returns (Y, Y', Y'').
vec3 curve_offset(vec2 c, float h, float x) {
    float t = x / (2.0 * h) + 0.5;
    float y1 = arc_offset(c.x, h, x), y2 = arc_offset(c.y, h, x);
    float s1 = arc_slope(c.x, x), s2 = arc_slope(c.y, x);
    return vec3(mix(y1, y2, t),
                mix(s1, s2, t) + (y2 - y1) / (2.0 * h),
                mix(arc_bend(c.x, x), arc_bend(c.y, x), t) + (s2 - s1) / h);
}

// Y'(x) alone (curve_offset's second component, without Y'').
float curve_slope(vec2 c, float h, float x) {
    float t = x / (2.0 * h) + 0.5;
    return mix(arc_slope(c.x, x), arc_slope(c.y, x), t) + (arc_offset(c.y, h, x) - arc_offset(c.x, h, x)) / (2.0 * h);
}

// Arc length of the curve from x = -h to x: 5-point Gauss-Legendre of
// sqrt(1 + Y'^2), the rule aerotrace.method.geometry.arc_length defines dashes by.
float arc_length(vec2 c, float h, float x) {
    const float gx[5] = float[5](-0.9061798459, -0.5384693101, 0.0, 0.5384693101, 0.9061798459);
    const float gw[5] = float[5](0.2369268851, 0.4786286705, 0.5688888889, 0.4786286705, 0.2369268851);
    float mid = 0.5 * (x - h), half_len = 0.5 * (x + h), total = 0.0;
    for (int i = 0; i < 5; ++i) {
        float slope = curve_slope(c, h, mid + half_len * gx[i]);
        total += gw[i] * sqrt(1.0 + slope * slope);
    }
    return total * half_len;
}

// Largest |Y| over the chord: each arc's sagitta bounds the blend.
float bulge(vec2 c, float h) {
    return max(abs(arc_offset(c.x, h, 0.0)), abs(arc_offset(c.y, h, 0.0)));
}

// The point of the curve piece (x in [-h, h]) closest to q: Newton on the
// derivative of the squared distance, from the foot point.  Where the curve
// is straight to within NEWTON_DONE over the distance that matters (the
// offset of a curve of curvature k from its tangent is k d^2 / 2), the foot
// point is already the answer to that accuracy and no step is taken: the
// step count is data-dependent, so a block of straight segments on a SIMD
// rasterizer runs one masked step instead of NEWTON_STEPS.  On the curve's
// concave side the second derivative falls towards 0 (and below it beyond
// the centre of curvature): the step's divisor is floored at NEWTON_FLOOR of
// the first term, so a step stays a descent and bounded there, while a point
// a metre inside a tight bend still converges in NEWTON_STEPS (a floor of the
// whole first term took dozens).  Returns (x, Y(x), Y'(x)) in the chord frame.
const int NEWTON_STEPS = 3;
const float NEWTON_DONE = 1e-5;    // metres
const float NEWTON_FLOOR = 0.05;

vec3 closest_on_curve(vec2 c, float h, vec2 q, float reach) {
    float x = clamp(q.x, -h, h);
    vec3 y = curve_offset(c, h, x);
    float k = max(abs(c.x), abs(c.y));
    int steps = 0.5 * k * reach * reach > NEWTON_DONE ? NEWTON_STEPS : 0;
    for (int i = 0; i < steps; ++i) {
        float g = (x - q.x) + (y.x - q.y) * y.y;
        float gp = 1.0 + y.y * y.y + (y.x - q.y) * y.z;
        x = clamp(x - g / max(gp, NEWTON_FLOOR * (1.0 + y.y * y.y)), -h, h);
        y = curve_offset(c, h, x);
    }
    return vec3(x, y.xy);
}

// The share of a profile f = (a, b) (footprint_profile) that lies below x
// from its centre: the trapezoid's cumulative distribution, quadratic over
// its slopes (b wide), linear over its top; a box of a for b = 0.
float profile_below(float x, vec2 f) {
    float support = 0.5 * (f.x + f.y);
    float e = support - min(abs(x), support);              // from the support's end
    float ramp = e < f.y ? e * e / (2.0 * max(f.y, 1e-30)) : e - 0.5 * f.y;
    float upper = 1.0 - ramp / f.x;
    return x >= 0.0 ? upper : 1.0 - upper;
}

// A profile f as the trace filters it: cut at +-reach from its centre (a
// pixel's lists reach no farther beyond a band) and renormalised, as (a, b,
// reach, mass): mass, the share of the whole profile inside the cut (1 where
// it cuts nothing).  So the filter is continuous where a band leaves the
// lists' reach, and its mass says how much of the footprint it holds.
vec4 cut_filter(vec2 f, float reach) {
    f.x = max(f.x, 1e-6);
    float r = min(reach, 0.5 * (f.x + f.y));
    return vec4(f, r, 2.0 * profile_below(r, f) - 1.0);     // the profile is symmetric
}

// The share of a cut filter g that lies below x from its centre (the cut's
// lower part, below -reach, is (1 - mass) / 2 of the profile).
float filter_below(float x, vec4 g) {
    return (profile_below(clamp(x, -g.z, g.z), g.xy) - 0.5 * (1.0 - g.w)) / g.w;
}

// (24)-(25) smooth: the share of a pixel's footprint, filter g across the
// band, that the band [-w, w] covers at distance dist.
float band_coverage(float dist, float w, vec4 g) {
    return (profile_below(clamp(dist + w, -g.z, g.z), g.xy) - profile_below(clamp(dist - w, -g.z, g.z), g.xy)) / g.w;
}

// Coverage of the ring r0 <= |d| < r1 (a plain line has r0 = 0).
float ring_coverage(float dist, vec2 ring, vec4 g) {
    return band_coverage(dist, ring.y, g) - (ring.x > 0.0 ? band_coverage(dist, ring.x, g) : 0.0);
}

// The filter of a box fw wide, uncut.
vec4 box_filter(float fw) {
    return vec4(fw, 0.0, 0.5 * fw, 1.0);
}

// Measure of the dash pattern's "on" part in [0, s] (pattern: on, off, on, off).
float dash_on_measure(float s, vec4 dash) {
    float period = dash.x + dash.y + dash.z + dash.w;
    float m = s - floor(s / period) * period;
    return floor(s / period) * (dash.x + dash.z) + clamp(m, 0.0, dash.x)
           + clamp(m - dash.x - dash.y, 0.0, dash.z);
}

// Fraction of a footprint of length fw along the curve, centred at arc length
// s, that falls on dashes: the exact box filter of the pattern.
float dash_coverage(float s, vec4 dash, float fw) {
    return (dash_on_measure(s + 0.5 * fw, dash) - dash_on_measure(s - 0.5 * fw, dash)) / fw;
}

// The pixel's footprint (steps jx, jy) seen across direction g: the sum of
// two boxes, |jx.g| and |jy.g| wide, a trapezoid (its profile: the exact
// filter of a straight edge by the pixel's square), as (wider, narrower).  A
// box of the same variance, narrower than the trapezoid's support, would
// show a pixel that reaches just past a line's edge as wholly inside it.
vec2 footprint_profile(vec2 jx, vec2 jy, vec2 g) {
    vec2 w = abs(vec2(dot(jx, g), dot(jy, g)));
    return vec2(max(w.x, w.y), min(w.x, w.y));
}

// Length of the box filter of the dash pattern along direction g (the
// curve's tangent): the box of the profile's variance.
float footprint(vec2 jx, vec2 jy, vec2 g) {
    return length(vec2(dot(jx, g), dot(jy, g)));
}
