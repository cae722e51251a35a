// The receiver's layer of warped moments (LVSM), blended across
// overlapping layer boundaries. Needs `moments_map` and the `bounds` of each cascade's layers
// declared first, and map_moments.glsl.
#ifndef DAYLIT_MAP_LAYERS_GLSL
#define DAYLIT_MAP_LAYERS_GLSL

// Layer j's lit fraction at depth t: the bound on its warped moments.
float layer_lit(uint c, uint j, vec2 uv, float t, float lo, float hi) {
    float overlap = frame.evsm.w;
    float w = layer_warp(t, lo, hi, overlap);
    // Two layers per texel: layer j in block j / 2, channels 2 (j % 2)..
    vec4 m4 = moments_at(c, uv, j / 2u, vec4(1.0));
    vec2 m = (j % 2u) == 0u ? m4.xy : m4.zw;
    // The variance floor in the layer's stretched depth.
    float s = 1.0 / max((hi - lo) * (1.0 + 2.0 * overlap), 1e-6);
    float floor_variance = frame.filtering.y * s * s;
    return chebyshev(m.x, m.y, w, floor_variance, frame.filtering.z);
}

// The layered lit fraction at receiver depth t (biased).
float layered_lit(uint c, vec2 uv, float t) {
    uint layers = max(frame.counts.y, 1u);
    vec4 b = bounds[c];
    float edges[5] = float[5](0.0, b.x, b.y, b.z, 1.0);
    edges[layers] = 1.0;
    uint j = 0u;
    while (j + 1u < layers && t > edges[j + 1u]) j++;
    float lo = edges[j], hi = edges[j + 1u];
    float e = frame.evsm.w * (hi - lo);
    float s = layer_lit(c, j, uv, t, lo, hi);
    // Receivers in the overlap blend the two layers across the boundary.
    if (j > 0u && t < lo + e) {
        float before = layer_lit(c, j - 1u, uv, t, edges[j - 1u], lo);
        s = mix(before, s, linstep(lo - e, lo + e, t));
    }
    if (j + 1u < layers && t > hi - e) {
        float after = layer_lit(c, j + 1u, uv, t, hi, edges[j + 2u]);
        s = mix(s, after, linstep(hi - e, hi + e, t));
    }
    return s;
}

#endif
