#version 450
#extension GL_GOOGLE_include_directive : require
// The bounds masks' senders (`culling::senders_by_bounds`): a side is a sender if a corner of
// some receiver slot's bounds lies in front of its plane by more than its ray offset.
layout(push_constant, std430) uniform CullingSendersConstants {
    uvec4 counts;  // x: elements per side
} pc;
#include "culling.glsl"
#define ELEMENTS_BINDING 0
#include "../../sky_elements.glsl"
#include "dispatch.glsl"
layout(local_size_x = 64) in;
layout(binding = 1, std430) readonly buffer Bounds { uint bounds[]; };
layout(binding = 2, std430) buffer Flags { uint flags[]; };

void main() {
    uint k = linear_invocation(64u);
    uint count = pc.counts.x;
    if (k >= 2u * count) return;
    uint e = k >= count ? k - count : k;
    vec3 n = elements[e].normal.xyz * (k >= count ? -1.0 : 1.0);
    vec4 p = elements[e].position;
    for (uint s = 0u; s < BOUND_SLOTS; s++) {
        if (bounds[6u * s + 3u] == 0u) continue;
        vec3 lo = vec3(from_ordered(~bounds[6u * s]), from_ordered(~bounds[6u * s + 1u]), from_ordered(~bounds[6u * s + 2u]));
        vec3 hi = vec3(from_ordered(bounds[6u * s + 3u]), from_ordered(bounds[6u * s + 4u]), from_ordered(bounds[6u * s + 5u]));
        vec3 corner = mix(lo, hi, greaterThanEqual(n, vec3(0.0)));
        if (dot(n, corner - p.xyz) > p.w) {
            flags[k] |= SENDER;
            return;
        }
    }
}
