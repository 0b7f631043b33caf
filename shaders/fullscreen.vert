#version 330 core
// One triangle that covers the viewport; the fragment shader does all the work.
// pass_depth places it at a window depth (the frame's passes are routed by
// depth, aerotrace/gpu/passes.py); left unset it is 0.5.
uniform float pass_depth = 0.5;

void main() {
    vec2 corner = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(corner * 2.0 - 1.0, 2.0 * pass_depth - 1.0, 1.0);
}
