#version 450
#extension GL_GOOGLE_include_directive : require
// variant alpha: BVH_ALPHA_BINDING=4
// Sky occlusion: per receiver element side, which of its rays see the sky and which meet a surface,
// one bit a ray each (src/renderer/sky_light/occlusion/twin.rs is the CPU twin and says why).
// Depends on the geometry only: run once, reused while the sun and sky change.
layout(push_constant, std430) uniform SkyOcclusionConstants {
    vec4 east;     // scene-space east and north: directions into the east-north-up frame; east.w 1:
    vec4 north;    // rays below the horizon are traced too (radiosity: the surfaces they meet)
    uvec4 counts;  // x: elements per side, y: rays per element, z: this chunk's first ray, w: its rays
} pc;
#define BVH_NODES_BINDING 1
#define BVH_TRIANGLES_BINDING 2
#include "../bvh.glsl"
#include "sky_transfer.glsl"
#include "dispatch.glsl"
layout(local_size_x = 64) in;
#define ELEMENTS_BINDING 0
#include "../sky_elements.glsl"
// Per side, the sky bits then the surface bits, one word of each per chunk of 32 rays
// (`compute_pass::RAYS_PER_CHUNK`, one dispatch a chunk): bit j % 32 of word j / 32 is ray j.
layout(binding = 3, std430) writeonly buffer Visibility { uint visibility[]; };

vec3 to_enu(vec3 v) {
    return vec3(dot(v, pc.east.xyz), dot(v, pc.north.xyz), v.y);
}

void main() {
    uint k = linear_invocation(64u);
    uint count = pc.counts.x;
    if (k >= 2u * count) return;
    vec3 origin, n;
    element_side(k, count, origin, n);
    uint rays = pc.counts.y, first = pc.counts.z, end = pc.counts.z + pc.counts.w;
    vec3 face = element_face(k, count);
    bool below = pc.east.w > 0.5;
    uint sky_word = 0u, surface_word = 0u;
    for (uint j = first; j < end; j++) {
        vec3 dir = sky_ray_direction(n, k, j, rays);
        bool above = to_enu(dir).z > 0.0;
        // Below the horizon the sky sends nothing: such a ray sees no sky, blocked or not.
        // Into the surface (a shading normal leaning past the face): neither sky nor surface.
        if ((!above && !below) || dot(dir, face) <= 0.0) continue;
        uint bit = 1u << (j % 32u);
        if (bvh_occluded(origin, dir, 0.0, uintBitsToFloat(0x7F800000u))) {
            surface_word |= bit;
        } else if (above) {
            sky_word |= bit;
        }
    }
    uint words = (rays + 31u) / 32u;
    visibility[k * 2u * words + first / 32u] = sky_word;
    visibility[k * 2u * words + words + first / 32u] = surface_word;
}
