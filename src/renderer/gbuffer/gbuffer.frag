#version 450
#extension GL_GOOGLE_include_directive : require
// variant surface: GBUFFER_SURFACE
// variant textured: MATERIALS
// variant surface_textured: GBUFFER_SURFACE MATERIALS
// The G-buffer's fragment stage. GBUFFER_SURFACE also writes which triangle the pixel sees and
// where on it (for the sky light's element lookup); MATERIALS samples each material's base
// colour texture and cuts alpha-tested surfaces where their alpha is under the cutoff.
#include "gbuffer_constants.glsl"

layout(location = 0) in vec3 world_position;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec3 albedo;
layout(location = 3) in float alpha;
layout(location = 4) in vec2 uv;
layout(location = 5) flat in uint material;

// One entry per triangle of the scene's index buffer: the triangle's geometric normal (unit,
// from its winding) and, in w, 1 if its object receives shadows. The CPU twin reads the same.
layout(binding = 0, std430) readonly buffer FaceNormals { vec4 face_normal[]; };

layout(location = 0) out vec4 out_normal;
layout(location = 1) out vec4 out_albedo;
layout(location = 2) out float out_view_depth;
layout(location = 3) out vec4 out_geometric_normal;

#ifdef MATERIALS
#define MATERIAL_BINDING 2
#include "material.glsl"
// Per triangle: log2 of its texture-coordinate units per metre (SceneGeometry::uv_density_log2).
layout(binding = 5, std430) readonly buffer TexelDensity { float texel_density[]; };
#endif

#ifdef GBUFFER_SURFACE
#include "sky_triangle.glsl"
layout(binding = 1, std430) readonly buffer Triangles { SkyTriangle triangles[]; };
// x: triangle + 1 (0: nothing), y, z: barycentric weights of corners 1 and 2 (float bits),
// w: 1 where the camera sees the triangle's back.
layout(location = 4) out uvec4 out_surface;

// Barycentric weights of corners 1 and 2 at p, in the triangle's plane.
vec2 barycentric(vec3 p, vec3 a, vec3 b, vec3 c) {
    vec3 e1 = b - a, e2 = c - a, d = p - a;
    float d00 = dot(e1, e1), d01 = dot(e1, e2), d11 = dot(e2, e2);
    float d20 = dot(d, e1), d21 = dot(d, e2);
    float denom = d00 * d11 - d01 * d01;
    if (!(abs(denom) > 0.0)) return vec2(0.0);
    return vec2(d11 * d20 - d01 * d21, d00 * d21 - d01 * d20) / denom;
}
#endif

void main() {
    vec3 n = normalize(world_normal);
    vec4 face = face_normal[gl_PrimitiveID];
    vec3 base = albedo;
#ifdef MATERIALS
    // The level of detail from the pixel's footprint, as the CPU twin computes it (it has no
    // derivatives): the distance and slope at this point and the triangle's texel density.
    vec3 to_point = world_position - pc.camera_position.xyz;
    float distance = length(to_point);
    float cos_view = dot(face.xyz, to_point) / max(distance, 1e-30);
    float lod = footprint_lod(texel_density[gl_PrimitiveID], distance, pc.pixel_angle, cos_view);
    vec4 texel = sample_material(material, uv, lod);
    if (!material_covers(material, alpha * texel.a)) discard;
    base *= texel.rgb;
#endif
    // Two-sided surfaces: shade the side the camera sees (the CPU twin flips by face too).
    if (!gl_FrontFacing) {
        n = -n;
        face.xyz = -face.xyz;
    }
    // w: 1 on a real surface, 2 on a virtual object's (AR; `GbufferConstants::virtual_triangles`).
    uint triangle = uint(gl_PrimitiveID);
    bool virtual_object = triangle >= pc.virtual_first && triangle < pc.virtual_end;
    out_normal = vec4(n, virtual_object ? 2.0 : 1.0);
    out_albedo = vec4(base, 1.0);
    out_view_depth = dot(world_position - pc.camera_position.xyz, pc.camera_forward.xyz);
    out_geometric_normal = face;
#ifdef GBUFFER_SURFACE
    // Fields one by one: a whole-struct copy out of a buffer is an instruction the pipeline
    // reflection does not take.
    vec3 a = triangles[gl_PrimitiveID].v0.xyz, b = triangles[gl_PrimitiveID].v1.xyz;
    vec2 uv = barycentric(world_position, a, b, triangles[gl_PrimitiveID].v2.xyz);
    out_surface = uvec4(uint(gl_PrimitiveID) + 1u, floatBitsToUint(uv.x), floatBitsToUint(uv.y), gl_FrontFacing ? 0u : 1u);
#endif
}
