#version 450
#extension GL_GOOGLE_include_directive : require
// HSM's lookup, first pass, one invocation a listed lookup (`receivers.comp`): the cells under
// PCF's kernel decide where their moments prove the answer (no texel in front of the
// receiver: lit; none behind it: shadowed), and every other lookup goes on the edge list
// `edges.comp` runs PCF over. A settled pixel is exactly what PCF would give. Two passes
// rather than a branch: a SIMD lane that takes PCF's branch makes its whole group wait
// (llvmpipe runs both sides of a branch masked; a GPU's warp does the same), so PCF runs over
// a list of its own pixels.
#include "dispatch.glsl"
#include "../map_types.glsl"
layout(push_constant, std430) uniform HsmClassifyConstants {
    uvec4 size;  // width, height of the view, the most groups a dispatch puts in x
} pc;
layout(local_size_x = 64) in;
layout(binding = 0, std140) uniform Frame { MapFrame frame; };
layout(binding = 1, r32f) uniform writeonly image2D visibility;
layout(binding = 2, rgba32f) uniform readonly image2D cells;
// Counts (HSM_COUNT_*), then a bit a cell.
layout(binding = 3, std430) buffer CellMarks { uint marks[]; };
#include "cells.glsl"
#include "settle.glsl"
layout(binding = 4, std430) readonly buffer LookupList { HsmLookup lookups[]; };
layout(binding = 5, std430) buffer EdgeList { uint edge_pixels[]; };
// The dispatch over the edge list, written by the last group.
layout(binding = 6, std430) writeonly buffer EdgeArgs { uint edge_args[]; };

shared uint group_edges, group_lit, edge_base;

void main() {
    uint k = linear_invocation(64u);
    if (gl_LocalInvocationIndex == 0u) {
        group_edges = 0u;
        group_lit = 0u;
    }
    barrier();
    bool edge = false;
    uint packed = 0u;
    if (k < marks[HSM_COUNT_LOOKUPS]) {
        packed = lookups[k].pixel;
        vec2 uv = vec2(lookups[k].u, lookups[k].v);
        vec2 grad = vec2(lookups[k].grad_u, lookups[k].grad_v);
        float s = hsm_settled(packed >> 30u, uv, lookups[k].depth, grad);
        if (s >= 0.0) {
            imageStore(visibility, hsm_pixel(packed), vec4(s));
            if (s > 0.5) atomicAdd(group_lit, 1u);
        } else {
            edge = true;
        }
    }
    uint mine = edge ? atomicAdd(group_edges, 1u) : 0u;
    barrier();
    if (gl_LocalInvocationIndex == 0u) {
        edge_base = group_edges > 0u ? atomicAdd(marks[HSM_COUNT_EDGES], group_edges) : 0u;
        if (group_lit > 0u) atomicAdd(marks[HSM_COUNT_SETTLED_LIT], group_lit);
    }
    barrier();
    // Without the cascade: its bit 30 is the band flag there.
    if (edge) edge_pixels[edge_base + mine] = packed & ~(3u << 30u);
    bool last = false;
    HSM_LAST_GROUP(HSM_COUNT_CLASSIFY_DONE, last)
    if (last) {
        uvec3 groups = hsm_list_groups(atomicAdd(marks[HSM_COUNT_EDGES], 0u), pc.size.z);
        for (int i = 0; i < 3; ++i) edge_args[i] = groups[i];
    }
}
