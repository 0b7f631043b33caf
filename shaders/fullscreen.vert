#version 330 core
// One triangle that covers the viewport; the fragment shader does all the work.
// pass_depth places it at a window depth (the frame's trace passes are routed
// by depth, app/gpu/passes.py); left unset (0), the passes without a
// depth test, and the base pass, which writes gl_FragDepth, ignore it.  No
// initializer: GLSL ES 3.00 (the web viewer) allows none on a uniform.
uniform float pass_depth;

void main() {
    vec2 corner = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(corner * 2.0 - 1.0, 2.0 * pass_depth - 1.0, 1.0);
}
