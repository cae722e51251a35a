#version 450
#extension GL_GOOGLE_include_directive : require
// variant fp16: MOMENT_FORMAT=rgba16f
// Moment generation: one invocation per depth texel of the atlas, writing its moments (and,
// for layered maps, one warped pair per layer). Mirrors `shadows::maps::twin::filter::moments`.
#ifndef MOMENT_FORMAT
#define MOMENT_FORMAT rgba32f
#endif
#include "moments.glsl"
layout(push_constant, std430) uniform MomentsConstants {
    uvec4 size;    // atlas width, tile size (= atlas height), layers, kind (0 VSM, 1 EVSM, 2 MSM, 3 layered)
    vec4 params;   // c+, c-, layer overlap, 0
} pc;
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0, r32f) uniform readonly image2D depth_map;
layout(binding = 1, MOMENT_FORMAT) uniform writeonly image2D moments_map;
layout(binding = 2, std430) readonly buffer LayerBounds { vec4 bounds[4]; };

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    int tile = int(pc.size.y);
    if (p.x >= int(pc.size.x) || p.y >= tile) return;
    float d = imageLoad(depth_map, p).r;
    uint kind = pc.size.w;
    if (kind == 0u) {
        imageStore(moments_map, p, vec4(d, d * d, 0.0, 0.0));
    } else if (kind == 1u) {
        vec2 w = evsm_warp(d, pc.params.x, pc.params.y);
        imageStore(moments_map, p, vec4(w.x, w.x * w.x, w.y, w.y * w.y));
    } else if (kind == 2u) {
        imageStore(moments_map, p, msm_moments(d));
    } else {
        uint layers = max(pc.size.z, 1u);
        vec4 b = bounds[p.x / tile];
        float edges[5] = float[5](0.0, b.x, b.y, b.z, 1.0);
        edges[layers] = 1.0;
        // Two layers per texel: layer j in block j / 2, channels 2 (j % 2) and 2 (j % 2) + 1.
        for (uint j = 0u; j < layers; j += 2u) {
            float w0 = layer_warp(d, edges[j], edges[j + 1u], pc.params.z);
            float w1 = j + 1u < layers ? layer_warp(d, edges[j + 1u], edges[min(j + 2u, 4u)], pc.params.z) : 0.0;
            imageStore(moments_map, p + ivec2(0, int(j / 2u) * tile), vec4(w0, w0 * w0, w1, w1 * w1));
        }
    }
}
