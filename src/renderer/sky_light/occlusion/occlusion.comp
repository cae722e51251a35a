#version 450
#extension GL_GOOGLE_include_directive : require
// variant alpha: BVH_ALPHA_BINDING=4
// Sky occlusion: per receiver element and side, the transfer of its visible sky onto the 9 SH
// coefficients (src/renderer/sky_light/occlusion/twin.rs is the CPU twin and says why). Depends on the
// geometry only: run once, reused while the sun and sky change.
layout(push_constant, std430) uniform SkyOcclusionConstants {
    vec4 east;     // scene-space east and north: directions into the SH's east-north-up frame
    vec4 north;
    uvec4 counts;  // x: elements per side, y: rays per element, z: this chunk's first ray, w: its rays
} pc;
#define BVH_NODES_BINDING 1
#define BVH_TRIANGLES_BINDING 2
#include "../bvh.glsl"
#include "sky_transfer.glsl"
#include "dispatch.glsl"
layout(local_size_x = 64) in;
struct SkyElement {
    vec4 position;  // w: the ray origin's offset along the normal
    vec4 normal;
};
layout(binding = 0, std430) readonly buffer Elements { SkyElement elements[]; };
// Written by the first chunk of rays, then read and carried on by each next one (one dispatch per
// chunk: see `compute_pass::RAYS_PER_CHUNK`), so the sum runs in the twin's order.
layout(binding = 3, std430) buffer Transfer { float transfer[]; };

vec3 to_enu(vec3 v) {
    return vec3(dot(v, pc.east.xyz), dot(v, pc.north.xyz), v.y);
}

void main() {
    uint k = linear_invocation(64u);
    uint count = pc.counts.x;
    if (k >= 2u * count) return;
    uint side = k / count;
    uint index = k - side * count;
    vec3 n = elements[index].normal.xyz * (side == 0u ? 1.0 : -1.0);
    vec4 position = elements[index].position;
    vec3 origin = position.xyz + n * position.w;
    float y[9];
    sh_basis(to_enu(n), y);
    float t[9];
    uint rays = pc.counts.y, first = pc.counts.z, end = pc.counts.z + pc.counts.w;
    for (uint c = 0u; c < 9u; c++) t[c] = first == 0u ? cosine_lobe(c) * y[c] : transfer[9u * k + c];
    float weight = SKY_PI / float(rays);
    for (uint j = first; j < end; j++) {
        vec3 dir = sky_ray_direction(n, k, j, rays);
        vec3 enu = to_enu(dir);
        // Only sky above the horizon can be blocked (see the CPU twin).
        if (enu.z > 0.0 && bvh_occluded(origin, dir, 0.0, uintBitsToFloat(0x7F800000u))) {
            float yj[9];
            sh_basis(enu, yj);
            for (uint c = 0u; c < 9u; c++) t[c] -= weight * yj[c];
        }
    }
    for (uint c = 0u; c < 9u; c++) transfer[9u * k + c] = t[c];
}
