#version 450
#extension GL_GOOGLE_include_directive : require
// PCF: bilinear percentage-closer tests over a kernel (rotated Poisson disc or grid), each
// tap's depth moved along the receiver plane.
#include "map_bindings.glsl"
layout(binding = 4, r32f) uniform readonly image2D depth_map;
#include "map_pcf.glsl"

float technique(uint c, vec3 q, float bias, vec2 grad, ivec2 p) {
    float angle = 6.28318530718 * map_noise(c, q.xy);
    return pcf_kernel(c, q, bias, grad, frame.filtering.x, frame.taps.x, frame.taps.y, angle);
}
#include "map_main.glsl"
