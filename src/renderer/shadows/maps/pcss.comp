#version 450
#extension GL_GOOGLE_include_directive : require
// PCSS: a blocker search over the region the sun's disc can see through, then PCF as wide as
// the penumbra the average blocker depth implies (for a directional sun of angular radius a,
// a blocker D metres above the receiver blurs its edge over 2 D tan a).
#include "map_bindings.glsl"
layout(binding = 4, r32f) uniform readonly image2D depth_map;
#include "map_pcf.glsl"

float technique(uint c, vec3 q, float bias, vec2 grad, ivec2 p) {
    float tan_a = frame.evsm.z, texel = frame.cascades[c].scale.x, range = frame.cascades[c].scale.y;
    float size = frame.cascades[c].tile.z, inv_size = frame.cascades[c].tile.w;
    float z = q.z - bias;
    float angle = 6.28318530718 * map_noise(c, q.xy);
    // Search as far as a blocker at the top of the map could reach.
    float search = clamp(z * range * tan_a / texel, 1.0, 32.0);
    float blockers = 0.0, depth_sum = 0.0;
    uint taps = frame.taps.z;
    for (uint j = 0u; j < taps; ++j) {
        vec2 o = kernel_offset(j, taps, 0u, search, angle) * inv_size;
        vec2 uv = q.xy + o;
        if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) continue;
        float d = imageLoad(depth_map, tile_texel(c, ivec2(floor(uv * size)))).r;
        if (d < z + dot(grad, o)) {
            blockers += 1.0;
            depth_sum += d;
        }
    }
    if (blockers == 0.0) return 1.0;
    float blocker = depth_sum / blockers;
    float penumbra = clamp((z - blocker) * range * tan_a / texel, 1.0, 32.0);
    return pcf_kernel(c, q, bias, grad, penumbra, frame.taps.w, 0u, angle);
}
#include "map_main.glsl"
