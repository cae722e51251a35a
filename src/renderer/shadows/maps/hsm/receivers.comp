#version 450
#extension GL_GOOGLE_include_directive : require
// HSM's receivers: every pixel with a lookup marks the cells that lookup will test (its
// cascade's, and the next cascade's in the blend band), so moments are made only where a
// receiver reads them (the first to set a cell's bit puts it on the cell list), and goes on a
// list: the lookup list with what the lookup needs, or, in a blend band, the edge list (PCF's
// pass, `edges.comp`, which takes both cascades). Pixels without a lookup (facing away, beside
// every map) get their visibility here. So the per-pixel set-up (position, cascade, map
// position, bias) runs once, and the later passes run over lists of the pixels they serve.
layout(push_constant, std430) uniform HsmReceiversConstants {
    uvec4 size;  // width, height of the view, the most groups a dispatch puts in x
} pc;
#include "pixel.glsl"
#include "../../facing.glsl"
#include "../map_types.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0, std140) uniform Frame { MapFrame frame; };
#include "../shadowmap.glsl"
layout(binding = 1, rgba32f) uniform readonly image2D geometric_normal;
layout(binding = 2, r32f) uniform readonly image2D view_depth;
layout(binding = 3, r32f) uniform writeonly image2D visibility;
// Counts (HSM_COUNT_*), then a bit a cell.
layout(binding = 4, std430) buffer CellMarks { uint marks[]; };
layout(binding = 5, std430) writeonly buffer CellList { uint cell_list[]; };
#include "cells.glsl"
layout(binding = 6, std430) writeonly buffer LookupList { HsmLookup lookups[]; };
layout(binding = 7, std430) writeonly buffer EdgeList { uint edge_pixels[]; };
// The dispatches over the cell list and the lookup list, written by the last group.
layout(binding = 8, std430) writeonly buffer CellArgs { uint cell_args[]; };
layout(binding = 9, std430) writeonly buffer LookupArgs { uint lookup_args[]; };

void mark(uint c, vec2 uv) {
    ivec2 first, last;
    if (!hsm_block(c, uv, first, last)) return;
    for (int y = first.y; y <= last.y; ++y) {
        for (int x = first.x; x <= last.x; ++x) {
            uint index = hsm_cell_index(c, ivec2(x, y));
            uint bit = 1u << (index & 31u);
            uint word = hsm_mark_word(index);
            // Most cells are marked already by a neighbour: a load, not an atomic.
            if ((marks[word] & bit) != 0u) continue;
            if ((atomicOr(marks[word], bit) & bit) == 0u) cell_list[atomicAdd(marks[HSM_COUNT_CELLS], 1u)] = index;
        }
    }
}

// The work group's entries, counted in shared memory and placed with one atomic each list.
shared uint group_lookups, group_edges, lookup_base, edge_base;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    bool inside = p.x < int(pc.size.x) && p.y < int(pc.size.y);
    if (gl_LocalInvocationIndex == 0u) {
        group_lookups = 0u;
        group_edges = 0u;
    }
    barrier();
    // What this pixel needs: nothing more (its visibility stored), a lookup, or PCF's pass.
    bool lookup = false, edge = false;
    HsmLookup entry;
    if (inside) {
        vec4 g = imageLoad(geometric_normal, p);
        float v = facing_visibility(g, frame.to_sun);
        if (v > 0.0 && g.w > 0.5) {
            float d = imageLoad(view_depth, p).r;
            vec3 world = receiver_position(p, d);
            uint c = cascade_for(d);
            float bias;
            vec3 q = biased_map_position(c, world, g.xyz, bias);
            if (next_cascade_weight(c, d) > 0.0) {
                edge = true;
                if (in_map(q)) mark(c, q.xy);
                float b2;
                vec3 q2 = biased_map_position(c + 1u, world, g.xyz, b2);
                if (in_map(q2)) mark(c + 1u, q2.xy);
            } else if (in_map(q)) {
                lookup = true;
                mark(c, q.xy);
                vec2 grad = receiver_plane_gradient(c, g.xyz);
                entry = HsmLookup(hsm_pack_pixel(p, c), q.x, q.y, q.z - bias, grad.x, grad.y);
            } else {
                v = 1.0;
            }
        }
        if (!lookup && !edge) imageStore(visibility, p, vec4(v));
    }
    uint mine = 0u;
    if (lookup) mine = atomicAdd(group_lookups, 1u);
    if (edge) mine = atomicAdd(group_edges, 1u);
    barrier();
    if (gl_LocalInvocationIndex == 0u) {
        lookup_base = group_lookups > 0u ? atomicAdd(marks[HSM_COUNT_LOOKUPS], group_lookups) : 0u;
        edge_base = group_edges > 0u ? atomicAdd(marks[HSM_COUNT_EDGES], group_edges) : 0u;
        if (group_edges > 0u) atomicAdd(marks[HSM_COUNT_BAND], group_edges);
    }
    barrier();
    if (lookup) {
        // Field by field: a whole-struct store between layouts is an OpCopyLogical, which the
        // pipeline's reflection does not read.
        uint k = lookup_base + mine;
        lookups[k].pixel = entry.pixel;
        lookups[k].u = entry.u;
        lookups[k].v = entry.v;
        lookups[k].depth = entry.depth;
        lookups[k].grad_u = entry.grad_u;
        lookups[k].grad_v = entry.grad_v;
    }
    if (edge) edge_pixels[edge_base + mine] = hsm_pack_pixel(p, 0u) | HSM_BAND_PIXEL;
    bool last = false;
    HSM_LAST_GROUP(HSM_COUNT_RECEIVERS_DONE, last)
    if (last) {
        // An atomic read: the other groups' counts, not a stale copy.
        uvec3 cells = hsm_list_groups(atomicAdd(marks[HSM_COUNT_CELLS], 0u), pc.size.z);
        uvec3 looks = hsm_list_groups(atomicAdd(marks[HSM_COUNT_LOOKUPS], 0u), pc.size.z);
        for (int i = 0; i < 3; ++i) {
            cell_args[i] = cells[i];
            lookup_args[i] = looks[i];
        }
    }
}
