#version 450
#extension GL_GOOGLE_include_directive : require
// Volume extrusion: one invocation per silhouette. Writes the edge's side quad (two triangles,
// homogeneous vertices) |m| times, oriented by the sign of m, into the depth-pass list (from
// the start of the buffer) or the depth-fail list (from its end). The far side is the edge
// moved by -L times the caster's clamp, or the points at infinity (-L, 0). Mirrors
// `shadows::volumes::twin::extrude::side_quad`.
#include "volumes.glsl"
#include "dispatch.glsl"
layout(local_size_x = 64) in;
layout(binding = 0, std430) readonly buffer Frame { VolumeFrame frame; };
layout(binding = 1, std430) readonly buffer Positions { vec4 positions[]; };
layout(binding = 2, std430) readonly buffer Edges { uvec4 edges[]; };
layout(binding = 3, std430) readonly buffer EdgeCaster { uint edge_caster[]; };
layout(binding = 4, std430) readonly buffer States { CasterState states[]; };
layout(binding = 5, std430) readonly buffer Silhouettes { uvec2 silhouettes[]; };
layout(binding = 6, std430) buffer Counters { uint counters[]; };
layout(binding = 7, std430) writeonly buffer Quads { vec4 quad_vertices[]; };

vec4 extruded(vec3 p, vec3 l, float d) {
    return isinf(d) ? vec4(-l, 0.0) : vec4(p - l * d, 1.0);
}

void main() {
    uint i = linear_invocation(64u);
    if (i >= counters[COUNT_SILHOUETTES]) return;
    uvec2 s = silhouettes[i];
    int m = int(s.y);
    uint caster = edge_caster[s.x];
    uint mode = states[caster].mode;
    float clamp_d = states[caster].clamp;
    uvec4 e = edges[s.x];
    vec3 l = frame.to_sun.xyz;
    vec3 a = positions[e.x].xyz, b = positions[e.y].xyz;
    vec4 a1 = vec4(a, 1.0), b1 = vec4(b, 1.0);
    vec4 a2 = extruded(a, l, clamp_d), b2 = extruded(b, l, clamp_d);
    vec4 q[6];
    if (m > 0) {
        q = vec4[6](a1, a2, b2, a1, b2, b1);
    } else {
        q = vec4[6](a1, b1, b2, a1, b2, a2);
    }
    uint copies = uint(abs(m));
    uint capacity = frame.capacity.x;
    uint first;
    if (mode == MODE_DEPTH_PASS) {
        first = atomicAdd(counters[COUNT_DEPTH_PASS_QUADS], copies);
        if (first + copies > capacity) { atomicMax(counters[COUNT_OVERFLOW], 1u); return; }
    } else {
        uint k = atomicAdd(counters[COUNT_DEPTH_FAIL_QUADS], copies);
        if (k + copies > capacity) { atomicMax(counters[COUNT_OVERFLOW], 1u); return; }
        first = capacity - k - copies;
    }
    for (uint c = 0u; c < copies; ++c) {
        for (uint v = 0u; v < 6u; ++v) quad_vertices[6u * (first + c) + v] = q[v];
    }
}
