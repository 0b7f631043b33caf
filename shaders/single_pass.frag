#version 330 core
#include "trace.glsl"

// One pass: every pixel walks its list.
void main() {
    Pixel px = pixel_of(tile_origin + gl_FragCoord.xy);
    int tested;
    float seen;
    vec3 ground = ground_colour(px.hits, px.pos, px.jx, px.jy);
    vec3 colour = shade_domain(px.cell, px.listed, px.traced, ground, px.p0, px.pos, px.jx, px.jy, tested, seen);
    float keep;
    Along along;
    frag = vec4(finish(px, colour, ground, seen, keep, along), float(tested));
}
