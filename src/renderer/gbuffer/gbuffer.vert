#version 450
#extension GL_GOOGLE_include_directive : require
#include "gbuffer_constants.glsl"

#include "scene_vertex.glsl"

layout(location = 0) out vec3 world_position;
layout(location = 1) out vec3 world_normal;
layout(location = 2) out vec3 albedo;
layout(location = 3) out float alpha;
layout(location = 4) out vec2 uv;
layout(location = 5) flat out uint material;

void main() {
    world_position = in_position;
    world_normal = in_normal;
    albedo = in_albedo;
    alpha = in_alpha;
    uv = in_uv;
    material = in_material;
    // Shadow-volume caps are the same triangles drawn again by src/renderer/shadows/volumes/caps.vert with
    // this same `precise` expression, so both draws compute bit-identical depths and a cap never
    // fights the surface it lies on.
    precise vec4 clip = pc.view_projection * vec4(in_position, 1.0);
    gl_Position = clip;
}
