#version 450
#extension GL_GOOGLE_include_directive : require
// Sky light through occlusion: each pixel interpolates the irradiance of the three elements
// of its triangle's grid cell (`skylight::elements::cell`, mirrored here), Lambertian.
layout(push_constant, std430) uniform AmbientOccludedConstants {
    uvec4 size;  // width, height; z: elements per side
} pc;
#include "pixel.glsl"
#include "shading.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0, rgba32ui) uniform readonly uimage2D surface;
layout(binding = 1, rgba32f) uniform readonly image2D albedo;
layout(binding = 2, rgba32f) uniform image2D hdr;
#include "sky_triangle.glsl"
layout(binding = 3, std430) readonly buffer Triangles { SkyTriangle triangles[]; };
layout(binding = 4, std430) readonly buffer Irradiance { vec4 irradiance[]; };

uint element_of(uint i, uint j, uint n, uint offset, uvec3 corners) {
    if (i == 0u && j == 0u) return corners.x;
    if (i == n && j == 0u) return corners.y;
    if (i == 0u && j == n) return corners.z;
    uint linear = j * (n + 1u) - (j * (j > 0u ? j - 1u : 0u)) / 2u + i;
    return offset + linear - 1u - (linear > n ? 1u : 0u);
}

void main() {
    PIXEL_OR_RETURN(p)
    uvec4 s = imageLoad(surface, p);
    if (s.x == 0u) return;  // background
    uint t = s.x - 1u;
    uvec3 corners = triangles[t].corners.xyz;
    uint steps = triangles[t].grid.y;
    float n = float(steps);
    float sx = clamp(uintBitsToFloat(s.y), 0.0, 1.0) * n;
    float sy = clamp(uintBitsToFloat(s.z), 0.0, 1.0) * n;
    float fi = clamp(floor(sx), 0.0, n - 1.0);
    float fj = clamp(floor(sy), 0.0, n - 1.0 - fi);
    float fs = sx - fi, fr = sy - fj;
    uint i = uint(fi), j = uint(fj);
    uint base = s.w != 0u ? pc.size.z : 0u;
    uint off = triangles[t].grid.x;
    vec3 e;
    if (fs + fr <= 1.0) {
        e = irradiance[base + element_of(i, j, steps, off, corners)].rgb * (1.0 - fs - fr)
            + irradiance[base + element_of(i + 1u, j, steps, off, corners)].rgb * fs
            + irradiance[base + element_of(i, j + 1u, steps, off, corners)].rgb * fr;
    } else {
        e = irradiance[base + element_of(i + 1u, j + 1u, steps, off, corners)].rgb * (fs + fr - 1.0)
            + irradiance[base + element_of(i, j + 1u, steps, off, corners)].rgb * (1.0 - fs)
            + irradiance[base + element_of(i + 1u, j, steps, off, corners)].rgb * (1.0 - fr);
    }
    vec4 a = imageLoad(albedo, p);
    vec4 c = imageLoad(hdr, p);
    imageStore(hdr, p, vec4(c.rgb + ambient_term(a.rgb, e / 3.14159265358979), 1.0));
}
