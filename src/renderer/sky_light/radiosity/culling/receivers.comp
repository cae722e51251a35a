#version 450
#extension GL_GOOGLE_include_directive : require
// variant bv: BOUNDING_VOLUME
// Included by sky_light/culling/receivers_bv.comp and receivers_geometry.comp.
// Radiosity caster culling's triangle masks: per triangle, its elements become receivers if
// its object's bounds (BOUNDING_VOLUME: `culling::receivers_bv`, both sides) or its own
// bounds (`culling::receivers_geometry`, the sides the camera faces) meet the view volume.
layout(push_constant, std430) uniform CullingReceiversConstants {
    vec4 planes[5];
    vec4 eye;      // xyz
    uvec4 counts;  // x: elements per side, y: triangles
} pc;
#include "culling.glsl"
#include "sky_triangle.glsl"
#include "dispatch.glsl"
layout(local_size_x = 64) in;
layout(binding = 0, std430) readonly buffer Triangles { SkyTriangle triangles[]; };
layout(binding = 1, std430) readonly buffer FaceNormals { vec4 face_normals[]; };
// Per object: lo (xyz), hi (xyz).
layout(binding = 2, std430) readonly buffer ObjectBounds { vec4 object_bounds[]; };
layout(binding = 3, std430) buffer Flags { uint flags[]; };

// Mirrors `CullingView::intersects_box` (the planes read in place: SPIR-V reflection takes
// no copy of a push-constant array).
bool box_meets_view(vec3 lo, vec3 hi) {
    for (uint i = 0u; i < 5u; i++) {
        vec3 n = pc.planes[i].xyz;
        vec3 corner = mix(lo, hi, greaterThanEqual(n, vec3(0.0)));
        if (dot(n, corner) + pc.planes[i].w < -plane_margin(pc.planes[i].w)) return false;
    }
    return true;
}

void mark(uint e, bvec2 sides, uint count) {
    if (sides.x) atomicOr(flags[e], RECEIVER);
    if (sides.y) atomicOr(flags[count + e], RECEIVER);
}

void main() {
    uint t = linear_invocation(64u);
    if (t >= pc.counts.y) return;
    uint count = pc.counts.x;
#define tri triangles[t]
#ifdef BOUNDING_VOLUME
    uint object = tri.corners.w;
    if (!box_meets_view(object_bounds[2u * object].xyz, object_bounds[2u * object + 1u].xyz)) return;
    bvec2 sides = bvec2(true);
#else
    vec3 lo = min(min(tri.v0.xyz, tri.v1.xyz), tri.v2.xyz);
    vec3 hi = max(max(tri.v0.xyz, tri.v1.xyz), tri.v2.xyz);
    if (!box_meets_view(lo, hi)) return;
    // `culling::facing_sides`.
    vec3 to_eye = pc.eye.xyz - tri.v0.xyz;
    float s = dot(face_normals[t].xyz, to_eye);
    bool edge_on = abs(s) <= 1e-4 * length(to_eye);
    bvec2 sides = bvec2(s > 0.0 || edge_on, s < 0.0 || edge_on);
#endif
    mark(tri.corners.x, sides, count);
    mark(tri.corners.y, sides, count);
    mark(tri.corners.z, sides, count);
    uint own = own_elements(tri.grid.y);
    for (uint i = 0u; i < own; i++) mark(tri.grid.x + i, sides, count);
}
