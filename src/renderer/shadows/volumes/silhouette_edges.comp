#version 450
#extension GL_GOOGLE_include_directive : require
// Silhouette extraction, per edge: one invocation per extended-edge record. The record's own
// opposite vertices give its triangles; their facings, signed by the direction each runs the
// edge, sum to the multiplicity m. A silhouette (m != 0) is appended with its multiplicity
// (halved for a closed caster). Mirrors `shadows::volumes::twin::silhouette::extract_per_edge`.
#include "volumes.glsl"
#include "dispatch.glsl"
layout(local_size_x = 64) in;
layout(binding = 0, std430) readonly buffer Frame { VolumeFrame frame; };
layout(binding = 1, std430) readonly buffer Positions { vec4 positions[]; };
#include "volume_facing.glsl"
layout(binding = 2, std430) readonly buffer Edges { uvec4 edges[]; };
layout(binding = 3, std430) readonly buffer EdgeCaster { uint edge_caster[]; };
layout(binding = 4, std430) readonly buffer Casters { Caster casters[]; };
layout(binding = 5, std430) readonly buffer States { CasterState states[]; };
layout(binding = 6, std430) buffer Counters { uint counters[]; };
layout(binding = 7, std430) writeonly buffer Silhouettes { uvec2 silhouettes[]; };

void main() {
    uint r = linear_invocation(64u);
    if (r >= frame.sizes.y) return;
    uint c = edge_caster[r];
    if (states[c].mode == MODE_CULLED) return;
    uvec4 e = edges[r];
    vec3 l = frame.to_sun.xyz;
    bool closed = casters[c].info.x != 0u;
    int m = 0;
    for (int k = 0; k < 2; ++k) {
        uint o = e[2 + k];
        if (o == NO_TRIANGLE) continue;
        uint v = o & ~REVERSED;
        m += (o & REVERSED) == 0u ? facing_weight(triangle_facing(e.x, e.y, v, l), closed)
                                  : -facing_weight(triangle_facing(e.y, e.x, v, l), closed);
    }
    if (closed) m /= 2;
    if (m != 0) {
        uint i = atomicAdd(counters[COUNT_SILHOUETTES], 1u);
        silhouettes[i] = uvec2(r, uint(m));
    }
}
