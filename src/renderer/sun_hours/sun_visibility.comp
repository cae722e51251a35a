#version 450
#extension GL_GOOGLE_include_directive : require
// variant queries: SUN_QUERIES=1
// variant alpha: BVH_ALPHA_BINDING=6
// variant queries_alpha: SUN_QUERIES=1 BVH_ALPHA_BINDING=6
// Sun-hours visibility: whether each receiver sees the sun's centre (above the horizon, in
// front of its surface, no shadow caster towards it). The grid form answers every receiver
// against a batch of suns, 32 suns to a word; the query form answers one receiver at its own
// instant per query (the bisection). `visible` in src/renderer/sun_hours/twin/mod.rs is the CPU
// twin, traversing the same BVH the same way.
layout(push_constant, std430) uniform SunVisibilityConstants {
    // grid: x receivers, y suns, z words per receiver; queries: x queries.
    uvec4 counts;
} pc;
#define BVH_NODES_BINDING 1
#define BVH_TRIANGLES_BINDING 2
#define BVH_IDS_BINDING 3
#include "../sky_light/bvh.glsl"
#include "dispatch.glsl"
layout(local_size_x = 64) in;

struct Receiver {
    vec4 position;  // w: the ray origin's offset along the normal
    vec4 normal;
};
layout(binding = 0, std430) readonly buffer Receivers { Receiver receivers[]; };
#ifdef SUN_QUERIES
struct SunQuery {
    vec4 sun;        // scene-space direction; w 1 above the horizon
    uvec4 receiver;  // x: the receiver
};
layout(binding = 4, std430) readonly buffer Queries { SunQuery queries[]; };
#else
layout(binding = 4, std430) readonly buffer Suns { vec4 suns[]; };
#endif
layout(binding = 5, std430) writeonly buffer Visible { uint visible[]; };

bool sees(uint r, vec4 sun) {
    if (sun.w <= 0.5) return false;
    vec3 n = receivers[r].normal.xyz;
    if (dot(n, sun.xyz) <= 0.0) return false;
    vec3 origin = receivers[r].position.xyz + n * receivers[r].position.w;
    return !bvh_occluded_by(origin, sun.xyz, 0.0, uintBitsToFloat(0x7F800000u), true);
}

void main() {
    uint k = linear_invocation(64u);
#ifdef SUN_QUERIES
    if (k >= pc.counts.x) return;
    visible[k] = sees(queries[k].receiver.x, queries[k].sun) ? 1u : 0u;
#else
    // One invocation per receiver and word of 32 suns.
    uint words = pc.counts.z;
    if (k >= pc.counts.x * words) return;
    uint r = k / words;
    uint first = (k - r * words) * 32u;
    uint last = min(first + 32u, pc.counts.y);
    uint bits = 0u;
    for (uint s = first; s < last; s++) {
        if (sees(r, suns[s])) bits |= 1u << (s - first);
    }
    visible[k] = bits;
#endif
}
