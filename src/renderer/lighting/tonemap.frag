#version 450
#extension GL_GOOGLE_include_directive : require
// HDR to display sRGB, the frame's last pass: exposure scale, ACES fit, sRGB transfer function,
// one fragment a pixel of the 8-bit image it draws (the UNORM attachment stores the encoded
// value). The CPU twin is `shading::tonemap` (through `tonemap_channel` in shading.glsl).
layout(push_constant, std430) uniform TonemapConstants {
    vec4 exposure;  // x: the scale applied before the curve
    uvec4 size;
} pc;
#include "shading.glsl"
layout(binding = 0, rgba32f) uniform readonly image2D hdr;
layout(location = 0) out vec4 colour;

void main() {
    vec3 c = imageLoad(hdr, ivec2(gl_FragCoord.xy)).rgb;
    float s = pc.exposure.x;
    colour = vec4(tonemap_channel(c.r, s), tonemap_channel(c.g, s), tonemap_channel(c.b, s), 1.0);
}
