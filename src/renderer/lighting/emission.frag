#version 450
#extension GL_GOOGLE_include_directive : require
// Emitted light: the scene's triangles drawn again where the G-buffer's depth says they are the
// surface seen (depth test EQUAL, the same `precise` positions as gbuffer.vert), each writing its
// material's emission (factor times emissive texture, at the G-buffer's level of detail). The
// CPU twin adds the same at its primary hits (raycast.rs).
#include "../gbuffer/gbuffer_constants.glsl"

layout(location = 0) in vec3 world_position;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec3 albedo;
layout(location = 3) in float alpha;
layout(location = 4) in vec2 uv;
layout(location = 5) flat in uint material;

layout(binding = 0, std430) readonly buffer FaceNormals { vec4 face_normal[]; };
#define MATERIAL_BINDING 1
#include "material.glsl"
layout(binding = 4, std430) readonly buffer TexelDensity { float texel_density[]; };

layout(location = 0) out vec4 out_emission;

void main() {
    vec3 to_point = world_position - pc.camera_position.xyz;
    float distance = length(to_point);
    float cos_view = dot(face_normal[gl_PrimitiveID].xyz, to_point) / max(distance, 1e-30);
    float lod = footprint_lod(texel_density[gl_PrimitiveID], distance, pc.pixel_angle, cos_view);
    out_emission = vec4(material_emission(material, uv, lod), 1.0);
}
