#version 330 core
#include "trace.glsl"

// The pyramid's bake: one sample per pixel on a regular grid of the plane,
// bake_shift samples per cell side (log2), footprint one sample spacing (and
// fringe half its diagonal: unclamped).  Out: the texel as the pyramid holds
// it (app/gpu/farfield.py), linear RGB premultiplied by coverage, and
// coverage: 1 where the texel's cell lists anything, else 0 (nothing).
uniform int bake_shift;

void main() {
    ivec2 sample_index = ivec2(tile_origin + gl_FragCoord.xy);
    ivec2 cell = sample_index >> bake_shift;
    float step = cell_size / float(1 << bake_shift);
    vec2 p0 = (vec2(sample_index - (cell << bake_shift)) + 0.5) * step;
    bool on_grid = all(greaterThanEqual(cell, ivec2(0))) && all(lessThan(cell, grid_shape));
    vec2 pos = vec2(cell) * cell_size + p0, jx = vec2(step, 0.0), jy = vec2(0.0, step);
    int tested;
    float seen;
    vec3 colour = shade_domain(clamp(cell, ivec2(0), grid_shape - 1), on_grid, on_grid,
                               ground_colour(on_grid, pos, jx, jy), p0, pos, jx, jy, tested, seen);
    float listed = float(tested > 0);
    frag = vec4(colour * listed, listed);
}
