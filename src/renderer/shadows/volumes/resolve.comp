#version 450
#extension GL_GOOGLE_include_directive : require
// Stencil to visibility: a surface that faces the sun and receives shadows is in shadow where
// any volume counted it (stencil != 0, wrapping counts included); others keep the facing test.
layout(push_constant, std430) uniform VolumeResolveConstants {
    vec4 sun_direction;  // xyz towards the sun; w: 1 if above the horizon
    uvec4 size;
} pc;
#include "pixel.glsl"
#include "../facing.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0, rgba32f) uniform readonly image2D geometric_normal;
layout(binding = 1, std430) readonly buffer Stencil { uint stencil_bytes[]; };
layout(binding = 2, r32f) uniform writeonly image2D visibility;

void main() {
    PIXEL_OR_RETURN(p)
    vec4 g = imageLoad(geometric_normal, p);
    float v = facing_visibility(g, pc.sun_direction);
    uint i = uint(p.y) * pc.size.x + uint(p.x);
    uint s = (stencil_bytes[i / 4u] >> (8u * (i % 4u))) & 0xFFu;
    if (v > 0.0 && g.w > 0.5 && s != 0u) v = 0.0;
    imageStore(visibility, p, vec4(v));
}
