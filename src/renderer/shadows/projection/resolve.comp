#version 450
#extension GL_GOOGLE_include_directive : require
// Soft projection to visibility: a receiving surface facing the sun sees 1 - (the samples'
// summed weight where their shadows landed).
layout(push_constant, std430) uniform ProjectionResolveConstants {
    vec4 sun_direction;  // xyz towards the sun; w: 1 if above the horizon
    uvec4 size;
} pc;
#include "pixel.glsl"
#include "../facing.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0, rgba32f) uniform readonly image2D geometric_normal;
layout(binding = 1, r32f) uniform readonly image2D shadow_sum;
layout(binding = 2, r32f) uniform writeonly image2D visibility;

void main() {
    PIXEL_OR_RETURN(p)
    vec4 g = imageLoad(geometric_normal, p);
    float v = facing_visibility(g, pc.sun_direction);
    if (v > 0.0 && g.w > 0.5) v = clamp(1.0 - imageLoad(shadow_sum, p).r, 0.0, 1.0);
    imageStore(visibility, p, vec4(v));
}
