#version 450
#extension GL_GOOGLE_include_directive : require
// variant fp16: MOMENT_FORMAT=rgba16f
// EVSM4: moments of the positive and negative exponential warps; the smaller bound.
#ifndef MOMENT_FORMAT
#define MOMENT_FORMAT rgba32f
#endif
#include "map_bindings.glsl"
#include "moments.glsl"
layout(binding = 4, MOMENT_FORMAT) uniform readonly image2D moments_map;
#include "map_moments.glsl"

float technique(uint c, vec3 q, float bias, vec2 grad, ivec2 p) {
    vec2 e = evsm_warp(1.0, frame.evsm.x, frame.evsm.y);
    vec4 m = moments_at(c, q.xy, 0u, vec4(e.x, e.x * e.x, e.y, e.y * e.y));
    return evsm(m, q.z - bias, frame.evsm.x, frame.evsm.y, frame.filtering.y, frame.filtering.z);
}
#include "map_main.glsl"
