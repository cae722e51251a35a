#version 450
#extension GL_GOOGLE_include_directive : require
// Zero in every pixel: an AOV that no pass of this frame produces (the `indirect` AOV when
// the sky light has no bounce).
layout(push_constant, std430) uniform ClearImageConstants {
    uvec4 size;
} pc;
#include "pixel.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0, rgba32f) uniform writeonly image2D target;

void main() {
    PIXEL_OR_RETURN(p)
    imageStore(target, p, vec4(0.0));
}
