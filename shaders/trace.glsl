// Reverse tracing of a vector texture smoothed by spherical interpolation:
// one ray per pixel, its hit on the plane z = 0, the domain of the hit point,
// and the few segments that domain lists (method.md, steps 1-4).  Each pass
// is an entry file (*_pass.frag, bake.frag) that includes this one and has
// its own main().
//
// Compile-time variants (app/gpu/programs.py defines PAPER_MODE, SHOW_GRID,
// BRUTE_FORCE, FAR_FIELD, FAR_TAPS, FAR_TIER, TRACE_STYLED, TRACE_CURVED and
// CORRECTED after the entry file's #version, and the scene's GROUND_SURFACE,
// AREA_SURFACES and LONG_LISTS), so neither a GPU nor a software rasterizer
// pays for what a variant does not use.  The includes, in order: the method's
// geometry and the areas' (method.glsl, fill.glsl), the textures and lists
// (layout), a cell's list shaded (shade), the far field (farfield), a pixel's
// ray and footprint and the picture finished (pixel).

layout(location = 0) out vec4 frag;   // linear RGB; alpha = number of segments tested

const bool paper_mode = PAPER_MODE == 1;
const bool show_grid = SHOW_GRID == 1;

#include "method.glsl"
#include "fill.glsl"
#include "layout.glsl"
#include "shade.glsl"
#include "farfield.glsl"
#include "pixel.glsl"
