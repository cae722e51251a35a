#version 450
#extension GL_GOOGLE_include_directive : require
// CAFRAG's senders (`culling::senders_by_links`): the cells a receiver's link rays reach.
layout(push_constant, std430) uniform CullingLinkSendersConstants {
    uvec4 counts;  // x: elements per side, y: rays per element side
} pc;
#include "culling.glsl"
#include "sky_triangle.glsl"
#include "../../sky_cell.glsl"
#include "dispatch.glsl"
layout(local_size_x = 64) in;
layout(binding = 0, std430) readonly buffer Links { uvec4 links[]; };
layout(binding = 1, std430) readonly buffer Triangles { SkyTriangle triangles[]; };
layout(binding = 2, std430) buffer Flags { uint flags[]; };

void main() {
    uint k = linear_invocation(64u);
    uint count = pc.counts.x;
    // The receiver bit was set by an earlier pass; other invocations only add SENDER bits.
    if (k >= 2u * count || (atomicOr(flags[k], 0u) & RECEIVER) == 0u) return;
    uint rays = pc.counts.y;
    for (uint j = 0u; j < rays; j++) {
        uvec4 link = links[k * rays + j];
        if (link.x == 0u) continue;
        uint t = link.x - 1u;
        uvec3 e;
        vec3 w;
        sky_cell(uintBitsToFloat(link.y), uintBitsToFloat(link.z), triangles[t].grid.y, triangles[t].grid.x,
                 triangles[t].corners.xyz, link.w != 0u ? count : 0u, e, w);
        atomicOr(flags[e.x], SENDER);
        atomicOr(flags[e.y], SENDER);
        atomicOr(flags[e.z], SENDER);
    }
}
