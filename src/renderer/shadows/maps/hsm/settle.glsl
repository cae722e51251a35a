// HSM's test of a lookup against the cells under PCF's kernel. Needs `frame`, `cells`,
// `bounds` and `marks` declared, moments.glsl and cells.glsl.
#ifndef DAYLIT_HSM_SETTLE_GLSL
#define DAYLIT_HSM_SETTLE_GLSL

// The layer of cascade c that holds normalised depth z, and its edges.
uint hsm_layer(uint c, float z, out float lo, out float hi) {
    uint layers = max(frame.counts.y, 1u);
    vec4 b = bounds[c];
    float edges[5] = float[5](0.0, b.x, b.y, b.z, 1.0);
    edges[layers] = 1.0;
    uint j = 0u;
    while (j + 1u < layers && z > edges[j + 1u]) j++;
    lo = edges[j];
    hi = edges[j + 1u];
    return j;
}

vec2 layer_moments(vec4 m, uint j) {
    return (j % 2u) == 0u ? m.xy : m.zw;
}

// For PCF at map position uv of cascade c with its taps' depths within `depths` (near, far):
// 1 where every texel under the kernel lies behind the far one; 0 where every one lies in
// front of the near one; -1 where the cells cannot tell (or were not made: the receivers
// marked them, so that is only a guard).
float hsm_settled(uint c, vec2 uv, vec2 depths) {
    ivec2 first, last;
    if (!hsm_block(c, uv, first, last)) return -1.0;
    float overlap = frame.evsm.w, lo, hi;
    uint j_far = hsm_layer(c, depths.y, lo, hi);
    float w_far = layer_warp(depths.y, lo, hi, overlap);
    uint j_near = hsm_layer(c, depths.x, lo, hi);
    float w_near = layer_warp(depths.x, lo, hi, overlap);
    int side = hsm_cells_side(c);
    bool lit = true, shadowed = true;
    for (int y = first.y; y <= last.y; ++y) {
        for (int x = first.x; x <= last.x; ++x) {
            uint index = hsm_cell_index(c, ivec2(x, y));
            if ((marks[hsm_mark_word(index)] & (1u << (index & 31u))) == 0u) return -1.0;
            ivec2 at = hsm_cell_texel(c, ivec2(x, y));
            vec4 m = imageLoad(cells, at + ivec2(0, int(j_far / 2u) * side));
            lit = lit && hsm_none_at_or_below(layer_moments(m, j_far), w_far);
            if (shadowed) {
                if (j_near / 2u != j_far / 2u) m = imageLoad(cells, at + ivec2(0, int(j_near / 2u) * side));
                shadowed = hsm_none_at_or_above(layer_moments(m, j_near), w_near);
            }
            if (!lit && !shadowed) return -1.0;
        }
    }
    return lit ? 1.0 : 0.0;
}

#endif
