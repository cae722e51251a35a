#version 450
#extension GL_GOOGLE_include_directive : require
#include "gbuffer_constants.glsl"

layout(location = 0) in vec3 world_position;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec3 albedo;

layout(location = 0) out vec4 out_normal;
layout(location = 1) out vec4 out_albedo;
layout(location = 2) out float out_view_depth;

void main() {
    vec3 n = normalize(world_normal);
    // Two-sided surfaces: shade the side the camera sees (the CPU twin flips by face too).
    if (!gl_FrontFacing) {
        n = -n;
    }
    out_normal = vec4(n, 1.0);
    out_albedo = vec4(albedo, 1.0);
    out_view_depth = dot(world_position - pc.camera_position.xyz, pc.camera_forward.xyz);
}
