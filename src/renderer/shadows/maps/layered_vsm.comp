#version 450
#extension GL_GOOGLE_include_directive : require
// variant fp16: MOMENT_FORMAT=rgba16f
// Layered VSM (LVSM; per cascade in HSM): the receiver's layer of warped moments, blended across
// overlapping layer boundaries.
#ifndef MOMENT_FORMAT
#define MOMENT_FORMAT rgba32f
#endif
#include "map_bindings.glsl"
#include "moments.glsl"
layout(binding = 4, MOMENT_FORMAT) uniform readonly image2D moments_map;
layout(binding = 5, std430) readonly buffer LayerBounds { vec4 bounds[4]; };  // per cascade: interior bounds
#include "map_moments.glsl"

// Layer j's lit fraction at depth t: the bound on its warped moments.
float layer_lit(uint c, uint j, vec2 uv, float t, float lo, float hi) {
    float overlap = frame.evsm.w;
    float w = layer_warp(t, lo, hi, overlap);
    // Two layers per texel: layer j in block j / 2, channels 2 (j % 2)..
    vec4 m4 = moments_at(c, uv, j / 2u, vec4(1.0));
    vec2 m = (j % 2u) == 0u ? m4.xy : m4.zw;
    // The variance floor in the layer's stretched depth.
    float s = 1.0 / max((hi - lo) * (1.0 + 2.0 * overlap), 1e-6);
    return chebyshev(m.x, m.y, w, frame.filtering.y * s * s, frame.filtering.z);
}

float technique(uint c, vec3 q, float bias, vec2 grad, ivec2 p) {
    float t = q.z - bias;
    uint layers = max(frame.counts.y, 1u);
    vec4 b = bounds[c];
    float edges[5] = float[5](0.0, b.x, b.y, b.z, 1.0);
    edges[layers] = 1.0;
    uint j = 0u;
    while (j + 1u < layers && t > edges[j + 1u]) j++;
    float lo = edges[j], hi = edges[j + 1u];
    float e = frame.evsm.w * (hi - lo);
    float s = layer_lit(c, j, q.xy, t, lo, hi);
    // Receivers in the overlap blend the two layers across the boundary.
    if (j > 0u && t < lo + e) {
        s = mix(layer_lit(c, j - 1u, q.xy, t, edges[j - 1u], lo), s, linstep(lo - e, lo + e, t));
    }
    if (j + 1u < layers && t > hi - e) {
        s = mix(s, layer_lit(c, j + 1u, q.xy, t, hi, edges[j + 2u]), linstep(hi - e, hi + e, t));
    }
    return s;
}
#include "map_main.glsl"
