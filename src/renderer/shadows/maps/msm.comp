#version 450
#extension GL_GOOGLE_include_directive : require
// variant fp16: MOMENT_FORMAT=rgba16f
// MSM: four moments, Hamburger reconstruction with moment bias.
#ifndef MOMENT_FORMAT
#define MOMENT_FORMAT rgba32f
#endif
#include "map_bindings.glsl"
#include "moments.glsl"
layout(binding = 4, MOMENT_FORMAT) uniform readonly image2D moments_map;
#include "map_moments.glsl"

float technique(uint c, vec3 q, float bias, vec2 grad, ivec2 p) {
    vec4 m = moments_at(c, q.xy, 0u, vec4(1.0));
    // The moment bias states the format's precision in normalised depth (1e-3 for half
    // floats): a depth bias below it reads the receiver's own quantised moments as an occluder.
    // A map focused on its casters has small texels, so the slope bias alone can be smaller.
    return msm_hamburger(m, q.z - max(bias, frame.filtering.w), frame.filtering.w);
}
#include "map_main.glsl"
