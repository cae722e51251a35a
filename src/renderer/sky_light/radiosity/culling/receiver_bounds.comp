#version 450
#extension GL_GOOGLE_include_directive : require
// The receivers' bounds per object slot (`culling::receiver_bounds`): atomic max of
// ~ordered(min) and ordered(max); a slot left at zero holds no receiver.
layout(push_constant, std430) uniform CullingBoundsConstants {
    uvec4 counts;  // x: elements per side
} pc;
#include "culling.glsl"
#define ELEMENTS_BINDING 0
#include "../../sky_elements.glsl"
#include "dispatch.glsl"
layout(local_size_x = 64) in;
layout(binding = 1, std430) readonly buffer ElementObjects { uint element_objects[]; };
layout(binding = 2, std430) readonly buffer Flags { uint flags[]; };
layout(binding = 3, std430) buffer Bounds { uint bounds[]; };

void main() {
    uint k = linear_invocation(64u);
    uint count = pc.counts.x;
    if (k >= 2u * count || (flags[k] & RECEIVER) == 0u) return;
    uint e = k >= count ? k - count : k;
    uint slot = element_objects[e] % BOUND_SLOTS;
    vec3 p = elements[e].position.xyz;
    for (uint a = 0u; a < 3u; a++) {
        atomicMax(bounds[6u * slot + a], ~ordered(p[a]));
        atomicMax(bounds[6u * slot + 3u + a], ordered(p[a]));
    }
}
