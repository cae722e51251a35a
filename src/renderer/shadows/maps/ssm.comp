#version 450
#extension GL_GOOGLE_include_directive : require
// SSM: one nearest-texel depth comparison per pixel.
#include "map_bindings.glsl"
layout(binding = 4, r32f) uniform readonly image2D depth_map;
#include "map_pcf.glsl"

float technique(uint c, vec3 q, float bias, vec2 grad, ivec2 p) {
    return ssm_compare(c, q.xy, q.z - bias);
}
#include "map_main.glsl"
