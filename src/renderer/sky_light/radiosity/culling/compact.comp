#version 450
#extension GL_GOOGLE_include_directive : require
// Radiosity caster culling's list: every flagged side joins the list the gathers run over;
// every other side keeps its direct light (B = ρS in both of the solve's buffers) and no
// bounce. Counts receivers, senders and gathered sides into the solve's state.
layout(push_constant, std430) uniform CullingCompactConstants {
    uvec4 counts;  // x: elements per side
} pc;
#include "culling.glsl"
#include "dispatch.glsl"
layout(local_size_x = 64) in;
layout(binding = 0, std430) readonly buffer Flags { uint flags[]; };
layout(binding = 1, std430) readonly buffer Materials { vec4 materials[]; };
layout(binding = 2, std430) readonly buffer Sources { vec4 sources[]; };
layout(binding = 3, std430) writeonly buffer Radiance0 { vec4 radiance0[]; };
layout(binding = 4, std430) writeonly buffer Radiance1 { vec4 radiance1[]; };
layout(binding = 5, std430) writeonly buffer Bounce { vec4 bounce[]; };
// [0]: how many sides gather; then their indices.
layout(binding = 6, std430) buffer List { uint list[]; };
// `RadiosityState`: words 2, 3, 4 count receivers, senders and gathered sides.
layout(binding = 7, std430) buffer State { uint state[]; };

shared uint tally[3];

void main() {
    uint k = linear_invocation(64u);
    uint count = pc.counts.x;
    if (gl_LocalInvocationIndex == 0u) {
        tally[0] = 0u;
        tally[1] = 0u;
        tally[2] = 0u;
    }
    barrier();
    if (k < 2u * count) {
        uint f = flags[k];
        if (f != 0u) {
            list[1u + atomicAdd(list[0], 1u)] = k;
            atomicAdd(tally[2], 1u);
            if ((f & RECEIVER) != 0u) atomicAdd(tally[0], 1u);
            if ((f & SENDER) != 0u) atomicAdd(tally[1], 1u);
        } else {
            vec4 direct = vec4(materials[k >= count ? k - count : k].rgb * sources[k].rgb, 0.0);
            radiance0[k] = direct;
            radiance1[k] = direct;
            bounce[k] = vec4(0.0);
        }
    }
    barrier();
    if (gl_LocalInvocationIndex == 0u) {
        atomicAdd(state[2], tally[0]);
        atomicAdd(state[3], tally[1]);
        atomicAdd(state[4], tally[2]);
    }
}
