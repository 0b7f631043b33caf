#version 330 core
// A screen-aligned quad for the on-screen display, placed in pixels.
uniform vec2 screen;     // window size in pixels
uniform vec4 rect;       // x, y (top-left, y down), width, height in pixels
out vec2 uv;

void main() {
    vec2 corner = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1));
    uv = vec2(corner.x, corner.y);
    vec2 pixel = rect.xy + corner * rect.zw;
    gl_Position = vec4(pixel.x / screen.x * 2.0 - 1.0, 1.0 - pixel.y / screen.y * 2.0, 0.0, 1.0);
}
