#version 450
#extension GL_GOOGLE_include_directive : require
// Caps of shadow volumes, indexed into the welded caster positions (w: the caster's index).
// Near caps are the caster's own triangles, transformed with exactly the G-buffer's `precise`
// expression and pushed a hair farther, so each lies just behind the surface it caps; dark caps are moved away from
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
    if (pc.flags.x == 0u) {
        // A surface lying on a near cap is where the view ray enters that volume: the cap must
        // count as behind it (depth test failed), never in front. The caps of light-facing
        // triangles are bit-identical to their surfaces and the GREATER test already fails on
        // them; those of back-facing triangles of open casters are wound the other way, which
        // rasterises to slightly different depths. 1e-5 farther (about 160 depth ulps) makes
        // every tie go the same way. A camera on a cap's unlit side sees a surface whose
        // facing test gives 0 anyway.
        clip.z *= 1.0 - 1e-5;
    }
    gl_Position = clip;
}
