// Bilinear fetches from the moments atlas (tile: cascade in x, layer in y). Needs `moments_map`
// declared with MOMENT_FORMAT first.
#ifndef DAYLIT_MAP_MOMENTS_GLSL
#define DAYLIT_MAP_MOMENTS_GLSL

ivec2 moment_texel(uint c, uint layer, ivec2 t) {
    vec4 tile = frame.cascades[c].tile;
    int size = int(tile.z);
    return ivec2(tile.x, tile.y + float(layer) * tile.z) + clamp(t, ivec2(0), ivec2(size - 1));
}

// Moments at uv, filtered bilinearly; outside the map, an empty map's (nothing occludes).
vec4 moments_at(uint c, vec2 uv, uint layer, vec4 empty) {
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) return empty;
    vec2 t = uv * frame.cascades[c].tile.z - 0.5;
    ivec2 i = ivec2(floor(t));
    vec2 f = t - vec2(i);
    vec4 m00 = imageLoad(moments_map, moment_texel(c, layer, i));
    vec4 m10 = imageLoad(moments_map, moment_texel(c, layer, i + ivec2(1, 0)));
    vec4 m01 = imageLoad(moments_map, moment_texel(c, layer, i + ivec2(0, 1)));
    vec4 m11 = imageLoad(moments_map, moment_texel(c, layer, i + ivec2(1, 1)));
    return mix(mix(m00, m10, f.x), mix(m01, m11, f.x), f.y);
}

#endif
