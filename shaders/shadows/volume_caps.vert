#version 450
#extension GL_GOOGLE_include_directive : require
// Caps of shadow volumes, indexed into the welded caster positions (w: the caster's index).
// Near caps are the caster's own triangles, transformed with exactly the G-buffer's `precise`
// expression so each lies bit for bit on the surface it caps; dark caps are moved away from
// the sun by the caster's clamp.
#include "volumes.glsl"
layout(push_constant, std430) uniform VolumeCapsConstants {
    mat4 view_projection;
    vec4 to_sun;   // xyz
    uvec4 flags;   // x: 1 for dark caps
} pc;
layout(location = 0) in vec4 in_position;
layout(binding = 0, std430) readonly buffer States { CasterState states[]; };

void main() {
    vec3 p = in_position.xyz;
    if (pc.flags.x != 0u) {
        p -= pc.to_sun.xyz * states[uint(in_position.w)].clamp;
    }
    precise vec4 clip = pc.view_projection * vec4(p, 1.0);
    gl_Position = clip;
}
