#version 450
#extension GL_GOOGLE_include_directive : require
// variant monte_carlo: MONTE_CARLO
// Each element side's occluded sky irradiance under this frame's sky from sky-occlusion's bits
// (`sky_light::occlusion::twin::irradiance`, which says why): the open sky's SH irradiance times
// the visible share of the rays' sky radiance (`occluded`), or with MONTE_CARLO (radiosity) π/N
// times the sky radiance of the rays that see it; w: the fraction of the rays that meet a
// surface. The rays come a chunk a dispatch (llvmpipe ends an invocation's loops after 65535
// iterations): each chunk adds its rays to the side's sums and the last one writes E.
layout(push_constant, std430) uniform ElementIrradianceConstants {
    vec4 east;     // scene-space east and north: directions into the east-north-up frame
    vec4 north;
    uvec4 counts;  // x: elements per side, y: rays per side, z: this chunk's first ray, w: its rays
} pc;
#define ELEMENTS_BINDING 0
#include "../sky_elements.glsl"
#include "sky_transfer.glsl"
#define SKY_BINDING 3
#include "../../sky/sky.glsl"
#include "dispatch.glsl"
layout(local_size_x = 64) in;
// Per side, the sky bits then the surface bits (occlusion.comp).
layout(binding = 1, std430) readonly buffer Visibility { uint visibility[]; };
layout(binding = 2, std430) readonly buffer Sh { vec4 sh[9]; };
// Per side: the sky radiance of the rays that see it (w: the rays that meet a surface), and of
// all rays above the horizon.
layout(binding = 4, std430) buffer Sums { vec4 sums[]; };
layout(binding = 5, std430) writeonly buffer Irradiance { vec4 irradiance[]; };

vec3 to_enu(vec3 v) {
    return vec3(dot(v, pc.east.xyz), dot(v, pc.north.xyz), v.y);
}

float share(float seen, float above) {
    return above > 0.0 ? clamp(seen / above, 0.0, 1.0) : 0.0;
}

bool bit(uint base, uint j) {
    return (visibility[base + j / 32u] & (1u << (j % 32u))) != 0u;
}

void main() {
    uint k = linear_invocation(64u);
    uint count = pc.counts.x;
    if (k >= 2u * count) return;
    vec3 origin, n;
    element_side(k, count, origin, n);
    uint rays = pc.counts.y, first = pc.counts.z, end = pc.counts.z + pc.counts.w;
    uint words = (rays + 31u) / 32u;
    uint base = k * 2u * words;
    vec4 seen = first == 0u ? vec4(0.0) : sums[2u * k];
    vec3 above = first == 0u ? vec3(0.0) : sums[2u * k + 1u].rgb;
    for (uint j = first; j < end; j++) {
        if (bit(base + words, j)) seen.w += 1.0;
        vec3 enu = to_enu(sky_ray_direction(n, k, j, rays));
        if (enu.z <= 0.0) continue;
        vec3 l = sky_radiance(enu);
        above += l;
        if (bit(base, j)) seen.rgb += l;
    }
    sums[2u * k] = seen;
    sums[2u * k + 1u] = vec4(above, 0.0);
    if (end < rays) return;
#ifdef MONTE_CARLO
    vec3 e = seen.rgb * (SKY_PI / float(rays));
#else
    float y[9];
    sh_basis(to_enu(n), y);
    vec3 open = vec3(0.0);
    for (uint c = 0u; c < 9u; c++) open += sh[c].rgb * (cosine_lobe(c) * y[c]);
    vec3 e = max(open, vec3(0.0)) * vec3(share(seen.r, above.r), share(seen.g, above.g), share(seen.b, above.b));
#endif
    irradiance[k] = vec4(e, seen.w / float(rays));
}
