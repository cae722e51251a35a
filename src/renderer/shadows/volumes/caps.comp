#version 450
#extension GL_GOOGLE_include_directive : require
// Caps: one invocation per caster triangle. Near caps (depth-fail casters) turned towards the
// light; dark caps (clamped casters) turned away, drawn at the clamp by the cap vertex shader.
// A closed caster contributes its light-facing triangles only. Mirrors the caps part of
// `shadows::volumes::twin::extrude::extrude`. Dark caps of depth-pass casters fill their list from the start,
// of depth-fail ones from the end.
#include "volumes.glsl"
#include "dispatch.glsl"
layout(local_size_x = 64) in;
layout(binding = 0, std430) readonly buffer Frame { VolumeFrame frame; };
layout(binding = 1, std430) readonly buffer Positions { vec4 positions[]; };
#include "volume_facing.glsl"
layout(binding = 2, std430) readonly buffer Triangles { uvec4 triangles[]; };
layout(binding = 3, std430) readonly buffer Casters { Caster casters[]; };
layout(binding = 4, std430) readonly buffer States { CasterState states[]; };
layout(binding = 5, std430) buffer Counters { uint counters[]; };
layout(binding = 6, std430) writeonly buffer NearCaps { uint near_caps[]; };
layout(binding = 7, std430) writeonly buffer DarkCaps { uint dark_caps[]; };

void main() {
    uint t = linear_invocation(64u);
    if (t >= frame.sizes.z) return;
    uvec4 tri = triangles[t];
    uint mode = states[tri.w].mode;
    float clamp_d = states[tri.w].clamp;
    if (mode == MODE_CULLED) return;
    int f = triangle_facing(tri.x, tri.y, tri.z, frame.to_sun.xyz);
    bool closed = casters[tri.w].info.x != 0u;
    if (f == 0 || (closed && f < 0)) return;
    uvec3 towards = f > 0 ? tri.xyz : tri.xzy;
    uvec3 away = towards.xzy;
    uint capacity = frame.capacity.y;
    if (mode == MODE_DEPTH_FAIL) {
        uint i = atomicAdd(counters[COUNT_NEAR_CAPS], 1u);
        if (i < capacity) {
            near_caps[3u * i] = towards.x; near_caps[3u * i + 1u] = towards.y; near_caps[3u * i + 2u] = towards.z;
        }
    }
    if (states[tri.w].dark_caps != 0u) {
        uint slot;
        if (mode == MODE_DEPTH_PASS) {
            slot = atomicAdd(counters[COUNT_DARK_CAPS_PASS], 1u);
        } else {
            uint k = atomicAdd(counters[COUNT_DARK_CAPS_FAIL], 1u);
            slot = capacity - 1u - k;
        }
        if (slot < capacity) {
            dark_caps[3u * slot] = away.x; dark_caps[3u * slot + 1u] = away.y; dark_caps[3u * slot + 2u] = away.z;
        }
    }
}
