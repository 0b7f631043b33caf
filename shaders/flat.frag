#version 330 core
// Benchmark baseline: the cost of filling the frame and nothing else.
uniform vec3 background;
out vec4 frag;

void main() {
    frag = vec4(background, 0.0);
}
