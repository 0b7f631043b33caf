#version 330 core
#include "trace.glsl"

// A frame in which no pixel can be traced (app/gpu/visibility.py: the camera
// sees none of the grid, or the far field takes all of what it sees): sky,
// ground and the far field in one pass, with neither lists nor passes after.
void main() {
    Pixel px = pixel_of(tile_origin + gl_FragCoord.xy);
    vec3 ground = ground_colour(px.hits, px.pos, px.jx, px.jy);
    float keep;
    Along along;
    frag = vec4(finish(px, ground, ground, 1.0, keep, along), 0.0);
}
