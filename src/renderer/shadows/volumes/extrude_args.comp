#version 450
#extension GL_GOOGLE_include_directive : require
// One invocation: the indirect dispatch of the extrusion (one invocation per silhouette,
// spread over y past 65535 groups) and the count of edge records the extraction tested.
#include "volumes.glsl"
layout(local_size_x = 1) in;
layout(binding = 0, std430) readonly buffer Frame { VolumeFrame frame; };
layout(binding = 1, std430) readonly buffer Casters { Caster casters[]; };
layout(binding = 2, std430) readonly buffer States { CasterState states[]; };
layout(binding = 3, std430) buffer Counters { uint counters[]; };
layout(binding = 4, std430) writeonly buffer DispatchArgs { uvec4 dispatch; };

void main() {
    uint tested = 0u;
    for (uint c = 0u; c < frame.sizes.x; ++c) {
        if (states[c].mode != MODE_CULLED) tested += casters[c].info.z;
    }
    counters[COUNT_EDGES_TESTED] = tested;
    uint groups = (counters[COUNT_SILHOUETTES] + 63u) / 64u;
    uint x = min(groups, 65535u);
    uint y = x == 0u ? 1u : (groups + x - 1u) / x;
    dispatch = uvec4(max(x, 1u), y, 1u, 0u);
}
