#version 450
#extension GL_GOOGLE_include_directive : require
#include "gbuffer_constants.glsl"

layout(location = 0) in vec3 world_position;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec3 albedo;

// One entry per triangle of the scene's index buffer: the triangle's geometric normal (unit,
// from its winding) and, in w, 1 if its object receives shadows. The CPU twin reads the same.
layout(binding = 0, std430) readonly buffer FaceNormals { vec4 face_normal[]; };

layout(location = 0) out vec4 out_normal;
layout(location = 1) out vec4 out_albedo;
layout(location = 2) out float out_view_depth;
layout(location = 3) out vec4 out_geometric_normal;

void main() {
    vec3 n = normalize(world_normal);
    vec4 face = face_normal[gl_PrimitiveID];
    // Two-sided surfaces: shade the side the camera sees (the CPU twin flips by face too).
    if (!gl_FrontFacing) {
        n = -n;
        face.xyz = -face.xyz;
    }
    out_normal = vec4(n, 1.0);
    out_albedo = vec4(albedo, 1.0);
    out_view_depth = dot(world_position - pc.camera_position.xyz, pc.camera_forward.xyz);
    out_geometric_normal = face;
}
