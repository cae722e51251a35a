#version 450
#extension GL_GOOGLE_include_directive : require
// variant fp16: MOMENT_FORMAT=rgba16f
// HSM: each cascade a layered variance map, and the cascade's depth map where the moments do
// not settle the lit fraction. Where the receiver lies far enough in front of or behind
// everything the filter saw, Chebyshev's answer stands (one fetch a layer). Where it lies
// among the surfaces the filter saw, the bound can bleed light through the nearer one; there
// PCF over the cascade's depths decides, with CSM's kernel, so HSM is never less accurate than
// the cascades it is built on.
#ifndef MOMENT_FORMAT
#define MOMENT_FORMAT rgba32f
#endif
#include "map_bindings.glsl"
#include "moments.glsl"
layout(binding = 4, MOMENT_FORMAT) uniform readonly image2D moments_map;
layout(binding = 5, std430) readonly buffer LayerBounds { vec4 bounds[4]; };  // per cascade: interior bounds
layout(binding = 6, r32f) uniform readonly image2D depth_map;
#include "map_moments.glsl"
#include "map_layers.glsl"
#include "map_pcf.glsl"

float technique(uint c, vec3 q, float bias, vec2 grad, ivec2 p) {
    bool settled = true;
    float lit = layered_lit(c, q.xy, q.z - bias, settled);
    if (settled) return lit;
    float angle = 6.28318530718 * map_noise(c, q.xy);
    return pcf_kernel(c, q, bias, grad, frame.filtering.x, frame.taps.x, frame.taps.y, angle);
}
#include "map_main.glsl"
