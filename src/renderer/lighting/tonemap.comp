#version 450
#extension GL_GOOGLE_include_directive : require
// HDR to display sRGB: exposure scale, ACES fit, sRGB transfer function.
layout(push_constant, std430) uniform TonemapConstants {
    vec4 exposure;  // x: the scale applied before the curve
    uvec4 size;
} pc;
#include "pixel.glsl"
#include "shading.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0, rgba32f) uniform readonly image2D hdr;
layout(binding = 1, rgba8) uniform writeonly image2D ldr;

void main() {
    PIXEL_OR_RETURN(p)
    vec3 c = imageLoad(hdr, p).rgb;
    float s = pc.exposure.x;
    imageStore(ldr, p, vec4(tonemap_channel(c.r, s), tonemap_channel(c.g, s), tonemap_channel(c.b, s), 1.0));
}
