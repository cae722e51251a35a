#version 450
#extension GL_GOOGLE_include_directive : require
#include "gbuffer_constants.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec3 in_albedo;

layout(location = 0) out vec3 world_position;
layout(location = 1) out vec3 world_normal;
layout(location = 2) out vec3 albedo;


void main() {
    world_position = in_position;
    world_normal = in_normal;
    albedo = in_albedo;
    // Shadow-volume caps are the same triangles drawn again by src/renderer/shadows/volumes/caps.vert with
    // this same `precise` expression, so both draws compute bit-identical depths and a cap never
    // fights the surface it lies on.
    precise vec4 clip = pc.view_projection * vec4(in_position, 1.0);
    gl_Position = clip;
}
