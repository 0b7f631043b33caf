#version 330 core
// The on-screen display's text image (sRGB, premultiplied alpha), over the frame.
uniform sampler2D text;
in vec2 uv;
out vec4 colour;

void main() {
    colour = texture(text, uv);
}
