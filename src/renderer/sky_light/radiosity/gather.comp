#version 450
#extension GL_GOOGLE_include_directive : require
// variant culled: CULLED
// One Jacobi iteration of radiosity (`sky_light::radiosity::twin::gather`): each element side
// gathers the radiance its links see, G = H · mean B(hit) over the links that meet a surface (H:
// the share of its occlusion rays that do, sources' w), and B' = ρ (S + G). Each workgroup
// writes its maximum of the residual |B' - B| and of |B'| (luminance), which
// `radiosity_residual.comp` reduces (the twin says why the maximum). Once the solve has converged (the state's flag, set by the
// previous iteration's sum) an iteration only carries B over to the buffer it would write,
// so the solution is in the same buffer whether the frame's last gathers ran or not. With
// CULLED the sides come from radiosity caster culling's list.
layout(push_constant, std430) uniform RadiosityGatherConstants {
    uvec4 counts;  // x: elements per side, y: rays per element side
} pc;
#include "sky_triangle.glsl"
#include "../sky_cell.glsl"
#include "dispatch.glsl"
layout(local_size_x = 64) in;
layout(binding = 0, std430) readonly buffer Links { uvec4 links[]; };
layout(binding = 1, std430) readonly buffer Triangles { SkyTriangle triangles[]; };
layout(binding = 2, std430) readonly buffer Materials { vec4 materials[]; };
layout(binding = 3, std430) readonly buffer Sources { vec4 sources[]; };
layout(binding = 4, std430) readonly buffer Previous { vec4 previous[]; };
layout(binding = 5, std430) writeonly buffer Next { vec4 next[]; };
layout(binding = 6, std430) writeonly buffer Bounce { vec4 bounce[]; };
layout(binding = 7, std430) writeonly buffer Partials { vec2 partials[]; };
// `RadiosityState`: word 1 is 1 once converged.
layout(binding = 8, std430) readonly buffer State { uint state[]; };
#ifdef CULLED
layout(binding = 9, std430) readonly buffer List { uint list[]; };
#endif

shared vec2 partial[64];

vec3 at_link(uvec4 link, uint count) {
    if (link.x == 0u) return vec3(0.0);
    uint t = link.x - 1u;
    uvec3 e;
    vec3 w;
    sky_cell(uintBitsToFloat(link.y), uintBitsToFloat(link.z), triangles[t].grid.y, triangles[t].grid.x,
             triangles[t].corners.xyz, link.w != 0u ? count : 0u, e, w);
    return previous[e.x].rgb * w.x + previous[e.y].rgb * w.y + previous[e.z].rgb * w.z;
}

float luminance(vec3 c) { return 0.2126729 * c.r + 0.7151522 * c.g + 0.0721750 * c.b; }  // sky::colour

void main() {
    uint slot = linear_invocation(64u);
    uint count = pc.counts.x;
#ifdef CULLED
    bool gathers = slot < list[0];
    uint k = gathers ? list[1u + slot] : 0u;
#else
    bool gathers = slot < 2u * count;
    uint k = slot;
#endif
    bool converged = state[1] != 0u;
    vec2 change = vec2(0.0);
    if (gathers && converged) {
        next[k] = previous[k];
    } else if (gathers) {
        uint rays = pc.counts.y;
        vec3 sum = vec3(0.0);
        uint hits = 0u;
        for (uint j = 0u; j < rays; j++) {
            uvec4 link = links[k * rays + j];
            if (link.x == 0u) continue;
            sum += at_link(link, count);
            hits++;
        }
        // The share of the view the surfaces fill comes from the occlusion rays (sources' w).
        vec3 g = hits > 0u ? sum * (sources[k].w / float(hits)) : vec3(0.0);
        vec3 albedo = materials[k >= count ? k - count : k].rgb;
        vec3 b = albedo * (sources[k].rgb + g);
        next[k] = vec4(b, 0.0);
        bounce[k] = vec4(g, 0.0);
        change = vec2(luminance(abs(b - previous[k].rgb)), luminance(abs(b)));
    }
    if (converged) return;  // uniform: every invocation read the same flag
    uint l = gl_LocalInvocationIndex;
    partial[l] = change;
    barrier();
    for (uint s = 32u; s > 0u; s >>= 1u) {
        if (l < s) partial[l] = max(partial[l], partial[l + s]);
        barrier();
    }
    if (l == 0u) partials[gl_WorkGroupID.x + gl_WorkGroupID.y * gl_NumWorkGroups.x] = partial[0];
}
