// Depth-map comparisons: one bilinear percentage-closer test, and kernels of them. Needs
// `depth_map` (r32f, the atlas of cascade depths) declared first.
#ifndef DAYLIT_MAP_PCF_GLSL
#define DAYLIT_MAP_PCF_GLSL

// Lit fraction at map position uv for receiver depth z: the four texels around uv compared
// and weighted bilinearly (hardware PCF's filter).
float pcf_bilinear(uint c, vec2 uv, float z) {
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) return 1.0;
    vec2 t = uv * frame.cascades[c].tile.z - 0.5;
    ivec2 i = ivec2(floor(t));
    vec2 f = t - vec2(i);
    float s00 = z <= imageLoad(depth_map, tile_texel(c, i)).r ? 1.0 : 0.0;
    float s10 = z <= imageLoad(depth_map, tile_texel(c, i + ivec2(1, 0))).r ? 1.0 : 0.0;
    float s01 = z <= imageLoad(depth_map, tile_texel(c, i + ivec2(0, 1))).r ? 1.0 : 0.0;
    float s11 = z <= imageLoad(depth_map, tile_texel(c, i + ivec2(1, 1))).r ? 1.0 : 0.0;
    return mix(mix(s00, s10, f.x), mix(s01, s11, f.x), f.y);
}

// Nearest-texel comparison (plain shadow mapping).
float ssm_compare(uint c, vec2 uv, float z) {
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) return 1.0;
    ivec2 i = ivec2(floor(uv * frame.cascades[c].tile.z));
    return z <= imageLoad(depth_map, tile_texel(c, i)).r ? 1.0 : 0.0;
}

// The j-th of `taps` kernel offsets in texels, radius `r`: a Poisson disc rotated by `angle`,
// or an n x n grid.
vec2 kernel_offset(uint j, uint taps, uint grid, float r, float angle) {
    if (grid != 0u) {
        uint n = uint(max(round(sqrt(float(taps))), 1.0));
        vec2 ij = vec2(float(j % n), float(j / n));
        return n == 1u ? vec2(0.0) : (ij / float(n - 1u) * 2.0 - 1.0) * r;
    }
    vec2 d = frame.poisson[j].xy;
    float c = cos(angle), s = sin(angle);
    return vec2(c * d.x - s * d.y, s * d.x + c * d.y) * r;
}

// PCF over a kernel of radius `radius` texels, each tap's depth moved along the receiver
// plane (`grad`, depth per unit of u and v).
float pcf_kernel(uint c, vec3 q, float bias, vec2 grad, float radius, uint taps, uint grid, float angle) {
    uint n = grid != 0u ? uint(max(round(sqrt(float(taps))), 1.0)) : taps;
    uint count = grid != 0u ? n * n : taps;
    float lit = 0.0;
    for (uint j = 0u; j < count; ++j) {
        vec2 o = kernel_offset(j, taps, grid, radius, angle) * frame.cascades[c].tile.w;
        float z = q.z - bias + dot(grad, o);
        lit += pcf_bilinear(c, q.xy + o, z);
    }
    return lit / float(count);
}

#endif
