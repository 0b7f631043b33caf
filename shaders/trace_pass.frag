#version 330 core
#include "trace.glsl"

// A trace pass, drawn at its depth with the depth test EQUAL, so only blocks
// with pixels routed to it run it.  It adds what the lines change to
// the base pass's picture, blended additively: the weight of the trace in
// the picture (finish's keep: the far field's share and the sky's taken off)
// times what the traced colour changes, corrected along the footprint's long
// side as the base pass corrected the ground (handoff.glsl).
#include "handoff.glsl"

void main() {
    Pixel px = pixel_of(tile_origin + gl_FragCoord.xy);
    Handoff base = handoff();
    int tested;
    float seen;
    vec3 colour = shade_domain(px.cell, px.listed, px.traced, base.ground, px.p0, px.pos, px.jx, px.jy, tested,
                               seen);
    frag = vec4(added(px, base, colour, seen), float(tested));
}
