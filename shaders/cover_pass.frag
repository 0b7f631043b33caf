#version 330 core
#include "trace.glsl"

// The cover pass, over the cells whose list is one fill marker (an area that
// covers the cell whole): what shade_domain gives for that list, the area's
// fill over the ground at full coverage, without a list walked; added to the
// base pass's picture as a trace pass's (handoff.glsl).
#include "handoff.glsl"

void main() {
    Pixel px = pixel_of(tile_origin + gl_FragCoord.xy);
    Handoff base = handoff();
    bool curved;
    uint marker = list_entry(int(list_head(px.cell, curved) >> COUNT_BITS), 0);
    int first = STYLE_TEXELS * int((marker >> MARKER_SHIFT) & MARKER_POLYLINE_MASK);
    vec4 line = texelFetch(styles, texel(first + STYLE_LINE, shift_styles), 0);
    int surface = int(texelFetch(styles, texel(first + STYLE_REST, shift_styles), 0).w);
    vec3 colour = mix(base.ground, line.rgb * area_factors(px.pos + grid_origin, px.jx, px.jy)[surface], line.a);
    frag = vec4(added(px, base, colour, 1.0), 1.0);
}
