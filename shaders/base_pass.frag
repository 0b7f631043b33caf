#version 330 core
#include "trace.glsl"

// The base pass: the picture without lines (sky, ground, the far field), the
// ground colour and its weight in the picture for the trace passes, and the
// depth that routes the pixel to them: its trace class's (TRACE_DEPTHS, by
// the class's bits: STYLED_CLASS where it lists a dashed or capped line,
// CURVED_CLASS where its block lists a curved segment: the trace variants
// with that code) where its list holds anything, 1 where the base pass is all.
layout(location = 1) out vec4 under;

void main() {
    Pixel px = pixel_of(tile_origin + gl_FragCoord.xy);
    vec3 ground = ground_colour(px.hits, px.pos, px.jx, px.jy);
    float keep;
    frag = vec4(finish(px, ground, ground, keep), 0.0);
    under = vec4(ground, px.ground * keep);
    bool curved;
    uint head = list_head(px.cell, curved);
    bool listed = px.listed && (head & COUNT_MASK) != 0u;
    // Cells one area covers whole go to the cover pass (contract.trace_depth).
    uint trace_class = ((head >> STYLED_SHIFT) & 1u) * STYLED_CLASS + uint(curved) * CURVED_CLASS;
    gl_FragDepth = !listed ? 1.0
                 : ((head >> COVERED_SHIFT) & 1u) != 0u ? COVER_DEPTH
                 : TRACE_DEPTHS[trace_class];
}
