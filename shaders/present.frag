#version 330 core
// The viewer's last step: the traced frame (linear RGB, segments tested in
// alpha; app/gpu/__init__.py Tracer.draw) to the window, sRGB-encoded, or as
// a heat map of the segments tested per pixel.  The frame may be traced at a
// lower resolution into the lower-left `traced` pixels of the texture (the
// dynamic resolution of a moving camera): it is upscaled bilinearly, and at
// full resolution every window pixel reads its own texel's centre.

uniform sampler2D frame;
uniform vec2 traced;         // pixels traced
uniform vec2 screen;         // window pixels
uniform bool heat;
uniform float heat_max;      // segments tested shown at the top of the scale

out vec4 colour;

// IEC 61966-2-1, as app/color.py linear_to_srgb.
vec3 linear_to_srgb(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));
}

// Black - blue - green - yellow - red over [0, 1], in sRGB.
vec3 heat_ramp(float x) {
    const vec3 stops[5] = vec3[5](vec3(0.0), vec3(0.1, 0.2, 0.9), vec3(0.1, 0.8, 0.3),
                                  vec3(0.95, 0.9, 0.1), vec3(0.95, 0.15, 0.1));
    float s = clamp(x, 0.0, 1.0) * 4.0;
    int i = min(int(s), 3);
    return mix(stops[i], stops[i + 1], s - float(i));
}

void main() {
    vec2 at = clamp(gl_FragCoord.xy * (traced / screen), vec2(0.5), traced - 0.5);
    vec4 texel = texture(frame, at / vec2(textureSize(frame, 0)));
    colour = vec4(heat ? heat_ramp(texel.a / heat_max) : linear_to_srgb(texel.rgb), 1.0);
}
