#version 450
#extension GL_GOOGLE_include_directive : require
// Silhouette extraction, per triangle, step 2: each edge record reads the facings of its
// triangles from the table and sums the same multiplicity as the per-edge method.
#include "volumes.glsl"
#include "dispatch.glsl"
layout(local_size_x = 64) in;
layout(binding = 0, std430) readonly buffer Frame { VolumeFrame frame; };
layout(binding = 1, std430) readonly buffer TriangleEdges { uvec4 edges[]; };
layout(binding = 2, std430) readonly buffer EdgeCaster { uint edge_caster[]; };
layout(binding = 3, std430) readonly buffer Casters { Caster casters[]; };
layout(binding = 4, std430) readonly buffer States { CasterState states[]; };
layout(binding = 5, std430) readonly buffer Facing { int facing[]; };
layout(binding = 6, std430) buffer Counters { uint counters[]; };
layout(binding = 7, std430) writeonly buffer Silhouettes { uvec2 silhouettes[]; };

void main() {
    uint r = linear_invocation(64u);
    if (r >= frame.sizes.y) return;
    uint c = edge_caster[r];
    if (states[c].mode == MODE_CULLED) return;
    uvec4 e = edges[r];
    bool closed = casters[c].info.x != 0u;
    int m = 0;
    for (int k = 0; k < 2; ++k) {
        uint t = e[2 + k];
        if (t == NO_TRIANGLE) continue;
        int f = facing_weight(facing[t & ~REVERSED], closed);
        m += (t & REVERSED) == 0u ? f : -f;
    }
    if (closed) m /= 2;
    if (m != 0) {
        uint i = atomicAdd(counters[COUNT_SILHOUETTES], 1u);
        silhouettes[i] = uvec2(r, uint(m));
    }
}
