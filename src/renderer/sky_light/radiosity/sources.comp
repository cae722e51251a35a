#version 450
#extension GL_GOOGLE_include_directive : require
// variant alpha: BVH_ALPHA_BINDING=7
// Each element side's direct light before its albedo: the sun through a shadow ray (casters
// only, where the object receives shadows) plus the occluded sky irradiance / π
// (`sky_light::radiosity::twin::sources`).
layout(push_constant, std430) uniform RadiositySourcesConstants {
    vec4 to_sun;      // xyz; w: 1 when the sun is above the horizon
    vec4 sun_colour;  // rgb: E_sun / π
    uvec4 counts;     // x: elements per side
} pc;
#define ELEMENTS_BINDING 0
#include "../sky_elements.glsl"
#define BVH_NODES_BINDING 1
#define BVH_TRIANGLES_BINDING 2
#define BVH_IDS_BINDING 3
#include "../bvh.glsl"
#include "dispatch.glsl"
layout(local_size_x = 64) in;
layout(binding = 4, std430) readonly buffer Materials { vec4 materials[]; };
layout(binding = 5, std430) readonly buffer Sky { vec4 sky[]; };
layout(binding = 6, std430) writeonly buffer Sources { vec4 sources[]; };

void main() {
    uint k = linear_invocation(64u);
    uint count = pc.counts.x;
    if (k >= 2u * count) return;
    vec3 origin, n;
    element_side(k, count, origin, n);
    vec3 l = pc.to_sun.xyz;
    float c = dot(n, l);
    bool receives = materials[k >= count ? k - count : k].w > 0.5;
    bool lit = pc.to_sun.w > 0.5 && c > 0.0
        && !(receives && bvh_occluded_by(origin, l, 0.0, uintBitsToFloat(0x7F800000u), true));
    vec3 sun = lit ? pc.sun_colour.rgb * c : vec3(0.0);
    // w: the fraction of the side's occlusion rays that meet a surface (the gather's bounce share).
    sources[k] = vec4(sun + sky[k].rgb / 3.14159265358979, sky[k].w);
}
