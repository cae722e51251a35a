#version 450
#extension GL_GOOGLE_include_directive : require
// Adds the emission pass's radiance to the lit image.
layout(push_constant, std430) uniform AddEmissionConstants {
    uvec4 size;
} pc;
#include "pixel.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0, rgba32f) uniform readonly image2D emission;
layout(binding = 1, rgba32f) uniform image2D hdr;

void main() {
    PIXEL_OR_RETURN(p)
    vec4 c = imageLoad(hdr, p);
    imageStore(hdr, p, vec4(c.rgb + imageLoad(emission, p).rgb, c.a));
}
