#version 450
#extension GL_GOOGLE_include_directive : require
// variant fp16: MOMENT_FORMAT=rgba16f HSM_CELLS_FP16
// HSM's lookup, first pass, one invocation a listed lookup (`receivers.comp`): the cells under
// PCF's kernel decide where their moments prove the answer (no texel in front of the
// receiver: lit; none behind it: shadowed), and every other lookup goes on the edge list
// `edges.comp` runs PCF over. A settled pixel is exactly what PCF would give. Two passes
// rather than a branch: a SIMD lane that takes PCF's branch makes its whole group wait
// (llvmpipe runs both sides of a branch masked; a GPU's warp does the same), so PCF runs over
// a list of its own pixels.
#ifndef MOMENT_FORMAT
#define MOMENT_FORMAT rgba32f
#endif
#include "dispatch.glsl"
#include "../map_types.glsl"
#include "../moments.glsl"
layout(push_constant, std430) uniform HsmClassifyConstants {
    uvec4 size;  // width, height of the view
} pc;
layout(local_size_x = 64) in;
layout(binding = 0, std140) uniform Frame { MapFrame frame; };
layout(binding = 1, r32f) uniform writeonly image2D visibility;
layout(binding = 2, MOMENT_FORMAT) uniform readonly image2D cells;
layout(binding = 3, std430) readonly buffer LayerBounds { vec4 bounds[4]; };  // per cascade: interior bounds
// Counts (HSM_COUNT_*), then a bit a cell.
layout(binding = 4, std430) buffer CellMarks { uint marks[]; };
#include "cells.glsl"
#include "settle.glsl"
layout(binding = 5, std430) readonly buffer LookupList { HsmLookup lookups[]; };
layout(binding = 6, std430) buffer EdgeList { uint edge_pixels[]; };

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
        HsmLookup e = lookups[k];
        packed = e.pixel;
        float s = hsm_settled(packed >> 30u, vec2(e.u, e.v), vec2(e.near, e.far));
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
    if (edge) edge_pixels[edge_base + mine] = packed;
}
