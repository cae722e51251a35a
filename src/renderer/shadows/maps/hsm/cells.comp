#version 450
#extension GL_GOOGLE_include_directive : require
// HSM's moments, in the cells the receivers marked (`receivers.comp`), one invocation a cell:
// the cell's 4 x 4 depth texels, their mean, and about that mean their variance and their
// covariances with the texel's offset from the cell's centre (offsets -1.5..1.5 texels on
// each axis), summed twice rather than as raw moments, so that no cancellation eats the
// spread of surfaces close together. Mirrors `shadows::maps::hsm::twin::cell_moments`.
#include "dispatch.glsl"
layout(push_constant, std430) uniform HsmCellsConstants {
    uvec4 size;    // tile size, cells a side per cascade, cells across the atlas
} pc;
layout(local_size_x = 64) in;
layout(binding = 0, r32f) uniform readonly image2D depth_map;
layout(binding = 1, rgba32f) uniform writeonly image2D cells;
// The marks buffer: word 0 (HSM_COUNT_CELLS) counts the listed cells.
layout(binding = 2, std430) readonly buffer CellCount { uint cell_count[]; };
layout(binding = 3, std430) readonly buffer CellList { uint cell_list[]; };

void main() {
    uint k = linear_invocation(64u);
    if (k >= cell_count[0]) return;
    int index = int(cell_list[k]);
    int tile = int(pc.size.x), side = int(pc.size.y), width = int(pc.size.z);
    ivec2 at = ivec2(index % width, index / width);
    int c = at.x / side;
    ivec2 cell = ivec2(at.x - c * side, at.y);
    float d[16];
    float sum = 0.0;
    for (int i = 0; i < 16; ++i) {
        // Clamped to the tile: a cell overhanging a tile whose size is no multiple of 4 is made
        // but never tested (`hsm_block`).
        ivec2 t = min(cell * 4 + ivec2(i % 4, i / 4), ivec2(tile - 1));
        d[i] = imageLoad(depth_map, ivec2(c * tile, 0) + t).r;
        sum += d[i];
    }
    float mean = sum / 16.0;
    float spread = 0.0, along_u = 0.0, along_v = 0.0;
    for (int i = 0; i < 16; ++i) {
        float e = d[i] - mean;
        spread += e * e;
        along_u += e * (float(i % 4) - 1.5);
        along_v += e * (float(i / 4) - 1.5);
    }
    imageStore(cells, at, vec4(mean, vec3(spread, along_u, along_v) / 16.0));
}
