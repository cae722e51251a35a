// Shared by the shadow-map lookups: the receiver's position from the G-buffer, the cascade in
// use, bias in its texels, texel fetches from the atlas. Needs the `frame` buffer declared
// (map_bindings.glsl). Functions read `frame` directly and take cascade indices: naga's SPIR-V
// reader (reflection) does not take the OpCopyLogical that struct copies compile to.
#ifndef DAYLIT_SHADOWMAP_GLSL
#define DAYLIT_SHADOWMAP_GLSL

// The receiver's world position at pixel p from its view depth.
vec3 receiver_position(ivec2 p, float view_depth) {
    float x = (float(p.x) + 0.5 - frame.intrinsics.z) / frame.intrinsics.x;
    float y = -(float(p.y) + 0.5 - frame.intrinsics.w) / frame.intrinsics.y;
    vec3 ray = frame.camera_forward.xyz + x * frame.camera_right.xyz + y * frame.camera_up.xyz;
    return frame.camera_position.xyz + ray * view_depth;
}

// The cascade for a view depth: the first whose far split lies beyond it.
uint cascade_for(float view_depth) {
    uint n = max(frame.counts.x, 1u);
    for (uint i = 0u; i + 1u < n; ++i) {
        if (view_depth < frame.cascades[i].scale.w) return i;
    }
    return n - 1u;
}

// How much of the next cascade a receiver at view depth d takes: 0 outside the blend band
// before cascade c's far split, rising to 1 at the split, so the seam does not show.
float next_cascade_weight(uint c, float d) {
    if (c + 1u >= max(frame.counts.x, 1u)) return 0.0;
    float far = frame.cascades[c].scale.w, near = frame.cascades[c].scale.z;
    float band = frame.bias.w * (far - near);
    if (band <= 0.0 || d <= far - band) return 0.0;
    return clamp((d - (far - band)) / band, 0.0, 1.0);
}

// Whether map position q lies across the map. A cascade is focused on where its casters' shadows
// can fall (`frusta::focus`): a receiver beside that area has no caster above it and is lit,
// whatever the technique's reading of the empty texels at the map's edge would say (MSM's
// moment bias reads an empty texel as partly occupied).
bool in_map(vec3 q) {
    return all(greaterThanEqual(q.xy, vec2(0.0))) && all(lessThanEqual(q.xy, vec2(1.0)));
}

// Map coordinates of the receiver for cascade c, moved along its geometric normal by the
// normal offset (in the cascade's texels, more at grazing light), and the depth bias in
// normalised depth (slope-scaled, in texels): the two biases that need no per-scene tuning.
vec3 biased_map_position(uint c, vec3 world, vec3 n, out float depth_bias) {
    float ndl = clamp(dot(n, frame.to_sun.xyz), 1e-3, 1.0);
    float sin_t = sqrt(max(1.0 - ndl * ndl, 0.0));
    float texel = frame.cascades[c].scale.x;
    vec3 moved = world + n * (frame.bias.y * texel * sin_t);
    vec4 q = frame.cascades[c].world_to_map * vec4(moved, 1.0);
    float slope = min(sin_t / ndl, 10.0);
    depth_bias = texel * (frame.bias.x * slope + 0.5) / max(frame.cascades[c].scale.y, 1e-6);
    // Receivers lie within the depth range by construction; the clamp keeps an empty texel
    // (depth 1) lit for anything at its far end.
    return vec3(q.xy, clamp(q.z, 0.0, 1.0));
}

// The receiver plane's depth gradient across the map: d(depth)/d(u, v) in normalised map
// units, from the geometric normal. With the map's rows a_i (world_to_map's linear part),
// a displacement along the plane satisfies (A^-T n) . (du, dv, dz) = 0, and A^-T n is
// (n.a_i / |a_i|^2) because the rows are orthogonal. Zero when receiver-plane bias is off.
vec2 receiver_plane_gradient(uint c, vec3 n) {
    if (frame.bias.z == 0.0) return vec2(0.0);
    mat4 m = frame.cascades[c].world_to_map;
    vec3 a0 = vec3(m[0][0], m[1][0], m[2][0]);
    vec3 a1 = vec3(m[0][1], m[1][1], m[2][1]);
    vec3 a2 = vec3(m[0][2], m[1][2], m[2][2]);
    float w0 = dot(n, a0) / dot(a0, a0), w1 = dot(n, a1) / dot(a1, a1), w2 = dot(n, a2) / dot(a2, a2);
    if (abs(w2) < 1e-9) return vec2(0.0);
    vec2 g = -vec2(w0, w1) / w2;
    // Clamped: at grazing light the plane would push the taps past any occluder.
    float big = max(abs(g.x), abs(g.y));
    return big > 4.0 ? g * (4.0 / big) : g;
}

// Interleaved gradient noise (Jimenez 2014): a per-pixel rotation for tap patterns.
float pixel_noise(ivec2 p) {
    return fract(52.9829189 * fract(0.06711056 * float(p.x) + 0.00583715 * float(p.y)));
}

// A tap-pattern rotation locked to the light's grid (cells of a quarter texel of cascade c):
// with stable cascades a point of the world keeps its rotation as the camera moves, so the
// kernel's noise does not crawl over the surfaces the way a per-pixel rotation does.
float map_noise(uint c, vec2 uv) {
    vec2 cell = floor((uv * frame.cascades[c].tile.z + frame.cascades[c].grid.xy) * 4.0);
    // Wrapped so the noise's arithmetic keeps its precision 10 km out.
    return pixel_noise(ivec2(mod(cell, 4096.0)));
}

// Texel (x, y) of cascade c's tile, clamped inside the tile.
ivec2 tile_texel(uint c, ivec2 t) {
    int size = int(frame.cascades[c].tile.z);
    return ivec2(frame.cascades[c].tile.xy) + clamp(t, ivec2(0), ivec2(size - 1));
}

#endif
