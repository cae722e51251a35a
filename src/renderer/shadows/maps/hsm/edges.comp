#version 450
#extension GL_GOOGLE_include_directive : require
// HSM's lookup, second pass: the pixels the cells could not settle and those in a cascade's
// blend band (listed by `classify.comp` and `receivers.comp`), one invocation each, with
// CSM's PCF over the cascade's depths where the cells still cannot tell.
// One invocation a listed pixel.
#define MAP_OWN_WORK_GROUP
layout(local_size_x = 64) in;
#include "../map_bindings.glsl"
#include "dispatch.glsl"
layout(binding = 4, rgba32f) uniform readonly image2D cells;
// Counts (HSM_COUNT_*), then a bit a cell.
layout(binding = 5, std430) readonly buffer CellMarks { uint marks[]; };
layout(binding = 6, std430) readonly buffer EdgeList { uint edge_pixels[]; };
layout(binding = 7, r32f) uniform readonly image2D depth_map;
#include "../map_pcf.glsl"
#include "cells.glsl"
#include "settle.glsl"

// Whether this pixel's cells are worth a test: a blend band's pixel (listed by the receivers)
// has not tried them; one the classification listed has, for its only cascade.
bool try_cells;

float technique(uint c, vec3 q, float bias, vec2 grad, ivec2 p) {
    float settled = try_cells ? hsm_settled(c, q.xy, q.z - bias, grad) : -1.0;
    if (settled >= 0.0) return settled;
    float angle = 6.28318530718 * map_noise(c, q.xy);
    return pcf_kernel(c, q, bias, grad, frame.filtering.x, frame.taps.x, frame.taps.y, angle);
}
#include "../map_pixel.glsl"

void main() {
    uint k = linear_invocation(64u);
    if (k >= marks[HSM_COUNT_EDGES]) return;
    uint packed = edge_pixels[k];
    try_cells = (packed & HSM_BAND_PIXEL) != 0u;
    ivec2 p = hsm_pixel(packed);
    imageStore(visibility, p, vec4(map_visibility(p)));
}
