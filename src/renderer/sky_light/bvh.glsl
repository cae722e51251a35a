// Traversal of the flat BVH of src/renderer/sky_light/twin/bvh.rs: any hit (mirrors `Bvh::occluded`) and,
// with BVH_IDS_BINDING defined, any hit on shadow casters only and the closest hit. The
// includer defines BVH_NODES_BINDING and BVH_TRIANGLES_BINDING; with BVH_ALPHA_BINDING (the
// scene has alpha-tested materials) hits are alpha tested (twin/bvh_alpha.rs), the alpha
// records and the material tables bound there and at the four bindings after it.
#ifndef DAYLIT_BVH_GLSL
#define DAYLIT_BVH_GLSL

struct BvhNode {
    vec3 lo;
    uint right_or_first;  // interior: the right child (the left follows the node); leaf: first triangle
    vec3 hi;
    uint count;           // triangles of a leaf, 0 for an interior node
};
layout(binding = BVH_NODES_BINDING, std430) readonly buffer BvhNodes { BvhNode nodes[]; };
layout(binding = BVH_TRIANGLES_BINDING, std430) readonly buffer BvhTriangles { vec4 corners[]; };
#ifdef BVH_IDS_BINDING
// Per triangle in leaf order: its scene index, bit 31 set where it casts shadows.
layout(binding = BVH_IDS_BINDING, std430) readonly buffer BvhIds { uint ids[]; };
#endif

#define BVH_STACK 49

// Möller-Trumbore's u, v (weights of corners 1 and 2) of a hit.
vec2 bvh_barycentric(uint tri, vec3 origin, vec3 dir) {
    vec3 v0 = corners[3u * tri].xyz;
    vec3 e1 = corners[3u * tri + 1u].xyz - v0;
    vec3 e2 = corners[3u * tri + 2u].xyz - v0;
    vec3 p = cross(dir, e2);
    float inv = 1.0 / dot(e1, p);
    vec3 s = origin - v0;
    vec3 q = cross(s, e1);
    return vec2(dot(s, p) * inv, dot(dir, q) * inv);
}

#ifdef BVH_ALPHA_BINDING
struct AlphaTriangle {
    vec2 uv0;
    vec2 uv1;
    vec2 uv2;
    float alpha0;
    float alpha1;
    float alpha2;
    uint material;
};
// Per leaf triangle: its record in alpha_triangles, or 0xFFFFFFFF without an alpha test.
layout(binding = BVH_ALPHA_BINDING, std430) readonly buffer BvhAlphaIndex { uint alpha_index[]; };
layout(binding = BVH_ALPHA_BINDING + 1, std430) readonly buffer BvhAlphaTriangles { AlphaTriangle alpha_triangles[]; };
#define MATERIAL_BINDING (BVH_ALPHA_BINDING + 2)
#include "material.glsl"

// Whether leaf triangle `tri` is there where the ray meets it.
bool bvh_covers(uint tri, vec3 origin, vec3 dir) {
    uint a = alpha_index[tri];
    if (a == 0xFFFFFFFFu) return true;
    vec2 b = bvh_barycentric(tri, origin, dir);
    float w = 1.0 - b.x - b.y;
    vec2 uv = alpha_triangles[a].uv0 * w + alpha_triangles[a].uv1 * b.x + alpha_triangles[a].uv2 * b.y;
    float alpha = alpha_triangles[a].alpha0 * w + alpha_triangles[a].alpha1 * b.x + alpha_triangles[a].alpha2 * b.y;
    uint m = alpha_triangles[a].material;
    // A ray has no width: far below any level, magnified.
    return material_covers(m, alpha * sample_material(m, uv, -1e30).a);
}
#else
bool bvh_covers(uint tri, vec3 origin, vec3 dir) {
    return true;
}
#endif

bool slab(vec3 lo, vec3 hi, vec3 origin, vec3 inv, float t_min, float t_max) {
    vec3 a = (lo - origin) * inv;
    vec3 b = (hi - origin) * inv;
    vec3 near = min(a, b);
    vec3 far = max(a, b);
    float t0 = max(max(max(near.x, near.y), near.z), t_min);
    float t1 = min(min(min(far.x, far.y), far.z), t_max);
    return t0 <= t1 || isnan(t0) || isnan(t1);
}

// Möller-Trumbore; -1 for a miss.
float bvh_intersect(uint tri, vec3 origin, vec3 dir) {
    vec3 v0 = corners[3u * tri].xyz;
    vec3 e1 = corners[3u * tri + 1u].xyz - v0;
    vec3 e2 = corners[3u * tri + 2u].xyz - v0;
    vec3 p = cross(dir, e2);
    float det = dot(e1, p);
    if (abs(det) < 1e-20) return -1.0;
    float inv = 1.0 / det;
    vec3 s = origin - v0;
    float u = dot(s, p) * inv;
    if (u < 0.0 || u > 1.0) return -1.0;
    vec3 q = cross(s, e1);
    float v = dot(dir, q) * inv;
    if (v < 0.0 || u + v > 1.0) return -1.0;
    return dot(e2, q) * inv;
}

// Whether the ray meets a triangle at t in (t_min, t_max); only shadow casters if asked.
bool bvh_occluded_by(vec3 origin, vec3 dir, float t_min, float t_max, bool casters_only) {
    if (nodes.length() == 0) return false;
    vec3 inv = 1.0 / dir;
    uint stack[BVH_STACK];
    uint top = 1u;
    stack[0] = 0u;
    while (top > 0u) {
        top -= 1u;
        uint index = stack[top];
        // Fields one by one (a whole-struct copy is an instruction the reflection does not take).
        if (!slab(nodes[index].lo, nodes[index].hi, origin, inv, t_min, t_max)) continue;
        uint count = nodes[index].count, link = nodes[index].right_or_first;
        if (count > 0u) {
            for (uint k = 0u; k < count; k++) {
#ifdef BVH_IDS_BINDING
                if (casters_only && (ids[link + k] & 0x80000000u) == 0u) continue;
#endif
                float t = bvh_intersect(link + k, origin, dir);
                if (t > t_min && t < t_max && bvh_covers(link + k, origin, dir)) return true;
            }
        } else if (top + 2u <= BVH_STACK) {
            stack[top] = link;
            stack[top + 1u] = index + 1u;
            top += 2u;
        }
    }
    return false;
}

bool bvh_occluded(vec3 origin, vec3 dir, float t_min, float t_max) {
    return bvh_occluded_by(origin, dir, t_min, t_max, false);
}

#ifdef BVH_IDS_BINDING
// The closest hit at t > 0 (a leaf-order triangle); false when the ray escapes.
bool bvh_closest(vec3 origin, vec3 dir, out uint hit) {
    hit = 0u;
    if (nodes.length() == 0) return false;
    vec3 inv = 1.0 / dir;
    float best = uintBitsToFloat(0x7F800000u);
    bool found = false;
    uint stack[BVH_STACK];
    uint top = 1u;
    stack[0] = 0u;
    while (top > 0u) {
        top -= 1u;
        uint index = stack[top];
        if (!slab(nodes[index].lo, nodes[index].hi, origin, inv, 0.0, best)) continue;
        uint count = nodes[index].count, link = nodes[index].right_or_first;
        if (count > 0u) {
            for (uint k = 0u; k < count; k++) {
                float t = bvh_intersect(link + k, origin, dir);
                if (t > 0.0 && t < best && bvh_covers(link + k, origin, dir)) {
                    best = t;
                    hit = link + k;
                    found = true;
                }
            }
        } else if (top + 2u <= BVH_STACK) {
            stack[top] = link;
            stack[top + 1u] = index + 1u;
            top += 2u;
        }
    }
    return found;
}
#endif

#endif
