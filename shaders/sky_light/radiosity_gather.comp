#version 450
#extension GL_GOOGLE_include_directive : require
// One Jacobi iteration of radiosity (`skylight::radiosity::gather`): each element side
// gathers the radiance its links see, G = mean B(hit), and B' = ρ (S + G). Each workgroup
// also writes its share of the residual Σ|B' - B| (luminance), summed on the host.
layout(push_constant, std430) uniform RadiosityGatherConstants {
    uvec4 counts;  // x: elements per side, y: rays per element side, z: this iteration's residual row
} pc;
#include "sky_triangle.glsl"
#include "sky_cell.glsl"
#include "dispatch.glsl"
layout(local_size_x = 64) in;
layout(binding = 0, std430) readonly buffer Links { uvec4 links[]; };
layout(binding = 1, std430) readonly buffer Triangles { SkyTriangle triangles[]; };
layout(binding = 2, std430) readonly buffer Materials { vec4 materials[]; };
layout(binding = 3, std430) readonly buffer Sources { vec4 sources[]; };
layout(binding = 4, std430) readonly buffer Previous { vec4 previous[]; };
layout(binding = 5, std430) writeonly buffer Next { vec4 next[]; };
layout(binding = 6, std430) writeonly buffer Bounce { vec4 bounce[]; };
layout(binding = 7, std430) writeonly buffer Residual { float residual[]; };

shared float partial[64];

vec3 at_link(uvec4 link, uint count) {
    if (link.x == 0u) return vec3(0.0);
    uint t = link.x - 1u;
    uvec3 e;
    vec3 w;
    sky_cell(uintBitsToFloat(link.y), uintBitsToFloat(link.z), triangles[t].grid.y, triangles[t].grid.x,
             triangles[t].corners.xyz, link.w != 0u ? count : 0u, e, w);
    return previous[e.x].rgb * w.x + previous[e.y].rgb * w.y + previous[e.z].rgb * w.z;
}

void main() {
    uint k = linear_invocation(64u);
    uint count = pc.counts.x;
    float change = 0.0;
    if (k < 2u * count) {
        uint rays = pc.counts.y;
        vec3 sum = vec3(0.0);
        for (uint j = 0u; j < rays; j++) sum += at_link(links[k * rays + j], count);
        vec3 g = sum / float(rays);
        vec3 albedo = materials[k >= count ? k - count : k].rgb;
        vec3 b = albedo * (sources[k].rgb + g);
        next[k] = vec4(b, 0.0);
        bounce[k] = vec4(g, 0.0);
        vec3 d = abs(b - previous[k].rgb);
        change = 0.2126729 * d.r + 0.7151522 * d.g + 0.0721750 * d.b;  // sky::colour::luminance
    }
    uint l = gl_LocalInvocationIndex;
    partial[l] = change;
    barrier();
    for (uint s = 32u; s > 0u; s >>= 1u) {
        if (l < s) partial[l] += partial[l + s];
        barrier();
    }
    if (l == 0u) {
        uint group = gl_WorkGroupID.x + gl_WorkGroupID.y * gl_NumWorkGroups.x;
        uint groups = gl_NumWorkGroups.x * gl_NumWorkGroups.y;
        residual[pc.counts.z * groups + group] = partial[0];
    }
}
