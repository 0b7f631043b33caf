// The method's geometry, function by function as in app/geometry.py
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

// (10): pr2, p0 within w of an end point.
bool end_disks(vec2 p0, vec2 p1, vec2 p2, float w) {
    return length(p0 - p1) < w || length(p0 - p2) < w;
}

// ---------------------------------------------------------------- Step 4
// (11)-(14): the reference circles as signed curvatures c1, c2 (see
// app.geometry.circle_curvatures): with the normal v_k = (a_k, b_k) in the
// chord frame (u, n), c_1 = a_1 sign(b_1) / h and c_2 = -a_2 sign(b_2) / h.
vec2 reference_circles(vec2 u, vec2 n, float h, vec2 v1, vec2 v2) {
    float c1 = dot(v1, u) * (dot(v1, n) < 0.0 ? -1.0 : 1.0);
    float c2 = -dot(v2, u) * (dot(v2, n) < 0.0 ? -1.0 : 1.0);
    return vec2(c1, c2) / h;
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

// Largest |Y| over the chord: each arc's sagitta bounds the blend.
float bulge(vec2 c, float h) {
    return max(abs(arc_offset(c.x, h, 0.0)), abs(arc_offset(c.y, h, 0.0)));
}

// The point of the curve piece (x in [-h, h]) closest to (x0, y0): Newton on
// the derivative of the squared distance, from the foot point.  Returns
// (x, Y(x)) in the chord frame.
vec2 closest_on_curve(vec2 c, float h, vec2 q) {
    float x = clamp(q.x, -h, h);
    for (int i = 0; i < 3; ++i) {
        vec3 y = curve_offset(c, h, x);
        float g = (x - q.x) + (y.x - q.y) * y.y;
        float gp = 1.0 + y.y * y.y + (y.x - q.y) * y.z;
        x = clamp(x - g / max(gp, 1.0 + y.y * y.y) , -h, h);
    }
    return vec2(x, curve_offset(c, h, x).x);
}

// (24)-(25) smooth: the fraction of a pixel's footprint, of width fw across
// the band, that the band [-w, w] covers at distance dist (a box filter).
float band_coverage(float dist, float w, float fw) {
    return clamp(min(dist + 0.5 * fw, w) - max(dist - 0.5 * fw, -w), 0.0, fw) / fw;
}

// Width of the pixel's footprint (steps jx, jy) measured along direction g.
float footprint(vec2 jx, vec2 jy, vec2 g) {
    return abs(dot(jx, g)) + abs(dot(jy, g));
}
