// HSM's test of a lookup against the cells under PCF's kernel. Needs `frame`, `cells` and
// `marks` declared, and cells.glsl.
#ifndef DAYLIT_HSM_SETTLE_GLSL
#define DAYLIT_HSM_SETTLE_GLSL

// For PCF at map position uv of cascade c, its taps comparing at `depth` moved along the
// receiver plane's gradient `grad` (per unit of u and v): 1 where every texel under the kernel
// lies behind the plane, 0 where every one lies in front of it, -1 where the cells cannot tell
// (or were not made: the receivers marked them, so that is only a guard). A tap compares the
// four texels around it, each within a texel of it on each axis, so a texel counts as behind
// (in front) only when it clears the plane at its own centre by the plane's rise over that
// texel: then every tap is lit (shadowed) whatever its offset, and PCF's answer is exactly 1 (0).
float hsm_settled(uint c, vec2 uv, float depth, vec2 grad) {
    ivec2 first, last;
    if (!hsm_block(c, uv, first, last)) return -1.0;
    float size = frame.cascades[c].tile.z;
    vec2 per_texel = grad / size;
    float margin = (abs(per_texel.x) + abs(per_texel.y)) * (1.0 + 1e-5);
    bool lit = true, shadowed = true;
    for (int y = first.y; y <= last.y; ++y) {
        for (int x = first.x; x <= last.x; ++x) {
            uint index = hsm_cell_index(c, ivec2(x, y));
            if ((marks[hsm_mark_word(index)] & (1u << (index & 31u))) == 0u) return -1.0;
            vec4 m = imageLoad(cells, hsm_cell_texel(c, ivec2(x, y)));
            vec2 centre = (vec2(x, y) * float(HSM_CELL) + 0.5 * float(HSM_CELL)) / size;
            vec2 h = hsm_heights(m, depth + dot(grad, centre - uv), per_texel);
            lit = lit && hsm_all_above(h, margin);
            shadowed = shadowed && hsm_all_below(h, margin);
            if (!lit && !shadowed) return -1.0;
        }
    }
    return lit ? 1.0 : 0.0;
}

#endif
