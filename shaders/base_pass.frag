#version 330 core
#include "trace.glsl"

// The base pass: the picture without lines (sky, ground, the far field),
// what the trace passes need of it (handoff.glsl: the ground colour and the
// trace's weight in the picture, the correction along the footprint's long
// side), and the depth that routes the pixel to them: its trace class's
// (TRACE_DEPTHS, by the class's bits: STYLED_CLASS where it lists a dashed or
// capped line, CURVED_CLASS where its block lists a curved segment: the
// trace variants with that code) where its list holds anything, 1 where the
// base pass is all; ALONG_DEPTH beyond it where the traced colour takes the
// correction (the passes' corrected variants).
layout(location = 1) out vec4 under;
layout(location = 2) out uvec4 along_out;   // packed_along

void main() {
    Pixel px = pixel_of(tile_origin + gl_FragCoord.xy);
    vec3 ground = ground_colour(px.hits, px.pos, px.jx, px.jy);
    float keep;
    Along along;
    frag = vec4(finish(px, ground, ground, 1.0, keep, along), 0.0);
    under = vec4(ground, px.ground * keep);
#if FAR_FIELD && FAR_TAPS
    along_out = packed_along(along);     // only rectangles with taps have the attachment (gpu/passes.py)
#endif
    bool curved;
    uint head = list_head(px.cell, curved);
    bool listed = px.listed && (head & COUNT_MASK) != 0u;
    // Cells one area covers whole go to the cover pass (contract.trace_depth, cover_depth).
    uint trace_class = ((head >> STYLED_SHIFT) & 1u) * STYLED_CLASS + uint(curved) * CURVED_CLASS;
    float corrected = along.share > 0.0 ? ALONG_DEPTH : 0.0;
    gl_FragDepth = !listed ? 1.0
                 : (((head >> COVERED_SHIFT) & 1u) != 0u ? COVER_DEPTH : TRACE_DEPTHS[trace_class]) + corrected;
}
