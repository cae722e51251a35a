#version 450
#extension GL_GOOGLE_include_directive : require
// variant fp16: MOMENT_FORMAT=rgba16f
// HSM's moments, in the cells the receivers marked (`receivers.comp`), one invocation a cell:
// the cell's 4 x 4 depth texels (clamped to the tile, as PCF clamps), and per layer the mean
// of their warps and the variance about that mean, summed twice rather than as E[w^2] - E[w]^2,
// so no cancellation eats the variance of surfaces close together. Two layers a texel (layer j
// in block j / 2, channels 2 (j % 2)..). Mirrors `shadows::maps::hsm::twin::cell_moments`.
#ifndef MOMENT_FORMAT
#define MOMENT_FORMAT rgba32f
#endif
#include "dispatch.glsl"
#include "../moments.glsl"
layout(push_constant, std430) uniform HsmCellsConstants {
    uvec4 size;    // tile size, cells a side per cascade, cells across the atlas, layers
    vec4 params;   // layer overlap
} pc;
layout(local_size_x = 64) in;
layout(binding = 0, r32f) uniform readonly image2D depth_map;
layout(binding = 1, MOMENT_FORMAT) uniform writeonly image2D cells;
layout(binding = 2, std430) readonly buffer LayerBounds { vec4 bounds[4]; };
// The marks buffer: word 0 (HSM_COUNT_CELLS) counts the listed cells.
layout(binding = 3, std430) readonly buffer CellCount { uint cell_count[]; };
layout(binding = 4, std430) readonly buffer CellList { uint cell_list[]; };

// Mean and variance of layer [lo, hi]'s warps of the 16 depths.
vec2 cell_moments(float d[16], float lo, float hi) {
    float sum = 0.0;
    for (int i = 0; i < 16; ++i) sum += layer_warp(d[i], lo, hi, pc.params.x);
    float mean = sum / 16.0;
    float spread = 0.0;
    for (int i = 0; i < 16; ++i) {
        float e = layer_warp(d[i], lo, hi, pc.params.x) - mean;
        spread += e * e;
    }
    return vec2(mean, spread / 16.0);
}

void main() {
    uint k = linear_invocation(64u);
    if (k >= cell_count[0]) return;
    int index = int(cell_list[k]);
    int tile = int(pc.size.x), side = int(pc.size.y), width = int(pc.size.z);
    ivec2 at = ivec2(index % width, index / width);
    int c = at.x / side;
    ivec2 cell = ivec2(at.x - c * side, at.y);
    float d[16];
    for (int i = 0; i < 16; ++i) {
        ivec2 t = clamp(cell * 4 + ivec2(i % 4, i / 4), ivec2(0), ivec2(tile - 1));
        d[i] = imageLoad(depth_map, ivec2(c * tile, 0) + t).r;
    }
    uint layers = max(pc.size.w, 1u);
    vec4 b = bounds[c];
    float edges[5] = float[5](0.0, b.x, b.y, b.z, 1.0);
    edges[layers] = 1.0;
    for (uint j = 0u; j < layers; j += 2u) {
        vec2 first = cell_moments(d, edges[j], edges[j + 1u]);
        vec2 second = j + 1u < layers ? cell_moments(d, edges[j + 1u], edges[min(j + 2u, 4u)]) : vec2(0.0);
        imageStore(cells, at + ivec2(0, int(j / 2u) * side), vec4(first, second));
    }
}
