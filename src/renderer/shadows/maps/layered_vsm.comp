#version 450
#extension GL_GOOGLE_include_directive : require
// variant fp16: MOMENT_FORMAT=rgba16f
// Layered VSM (LVSM): the receiver's layer of warped moments, blended across overlapping layer
// boundaries.
#ifndef MOMENT_FORMAT
#define MOMENT_FORMAT rgba32f
#endif
#include "map_bindings.glsl"
#include "moments.glsl"
layout(binding = 4, MOMENT_FORMAT) uniform readonly image2D moments_map;
layout(binding = 5, std430) readonly buffer LayerBounds { vec4 bounds[4]; };  // per cascade: interior bounds
#include "map_moments.glsl"
#include "map_layers.glsl"

float technique(uint c, vec3 q, float bias, vec2 grad, ivec2 p) {
    return layered_lit(c, q.xy, q.z - bias);
}
#include "map_main.glsl"
