// What the base pass leaves a pixel's trace and cover passes (base_pass.frag
// writes it, app/gpu/passes.py Target holds it): the ground under the lines
// and the trace's weight in the picture (base_under, RGBA32F); and, for the
// pixels routed to a pass's corrected variant (CORRECTED), the correction
// along the footprint's long side (base_along, RGBA32UI: pixel.glsl's Along
// as eight 16-bit fractions, pixel.glsl packed_along).
uniform sampler2D base_under;
#if CORRECTED
uniform usampler2D base_along;
#endif

struct Handoff {
    vec3 ground;
    float keep;      // the traced colour's weight: the pixel's ground share times finish's keep
    Along along;
};

Handoff handoff() {
    ivec2 at = ivec2(gl_FragCoord.xy);
    vec4 under = texelFetch(base_under, at, 0);
    Handoff h = Handoff(under.rgb, under.a, Along(under.rgb, 0.0, under.rgb, 0.0));
#if CORRECTED
    h.along = unpacked_along(texelFetch(base_along, at, 0));
#endif
    return h;
}

// What a pass adds to the base pass's picture for the traced colour: its
// weight times the corrected colour minus the corrected ground (the base
// pass drew that), in the condition's light.
vec3 added(Pixel px, Handoff base, vec3 colour, float seen) {
#if CORRECTED
    colour = along_corrected(colour, base.along, seen) - along_corrected(base.ground, base.along, 1.0);
#else
    colour -= base.ground;
#endif
    return lit(px) * base.keep * colour;
}
