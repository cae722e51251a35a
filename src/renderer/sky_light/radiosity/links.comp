#version 450
#extension GL_GOOGLE_include_directive : require
// variant alpha: BVH_ALPHA_BINDING=5
// Radiosity's links: per element side, the surfaces its cosine-distributed rays first meet
// (`sky_light::radiosity::twin::links`). Depends on the geometry only: run once, then reused.
layout(push_constant, std430) uniform RadiosityLinksConstants {
    uvec4 counts;  // x: elements per side, y: rays per element side, z: this chunk's first ray, w: its rays
} pc;
#define ELEMENTS_BINDING 0
#include "../sky_elements.glsl"
#define BVH_NODES_BINDING 1
#define BVH_TRIANGLES_BINDING 2
#define BVH_IDS_BINDING 3
#include "../bvh.glsl"
#include "../occlusion/sky_transfer.glsl"
#include "dispatch.glsl"
layout(local_size_x = 64) in;
// Per link: triangle + 1 (0: escaped), u and v (float bits), 1 for the triangle's back.
layout(binding = 4, std430) writeonly buffer Links { uvec4 links[]; };

void main() {
    uint k = linear_invocation(64u);
    uint count = pc.counts.x;
    if (k >= 2u * count) return;
    vec3 origin, n;
    element_side(k, count, origin, n);
    uint rays = pc.counts.y;
    uint seed = pcg_hash(k ^ 0x5bd1e995u);
    vec3 face = element_face(k, count);
    // One chunk of the rays a dispatch (`compute_pass::RAYS_PER_CHUNK`): each ray's link is its own.
    for (uint j = pc.counts.z; j < pc.counts.z + pc.counts.w; j++) {
        vec3 dir = sky_ray_direction(n, seed, j, rays);
        uint hit;
        uvec4 link = uvec4(0u);
        // Into its own surface: it meets nothing (`sky_light::occlusion::twin`).
        if (dot(dir, face) > 0.0 && bvh_closest(origin, dir, hit)) {
            vec2 uv = bvh_barycentric(hit, origin, dir);
            vec3 v0 = corners[3u * hit].xyz;
            vec3 face = cross(corners[3u * hit + 1u].xyz - v0, corners[3u * hit + 2u].xyz - v0);
            link = uvec4((ids[hit] & 0x7FFFFFFFu) + 1u, floatBitsToUint(uv.x), floatBitsToUint(uv.y),
                         dot(face, dir) > 0.0 ? 1u : 0u);
        }
        links[k * rays + j] = link;
    }
}
