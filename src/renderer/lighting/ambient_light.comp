#version 450
#extension GL_GOOGLE_include_directive : require
// Adds sky light on surfaces: irradiance from the sky's 9 SH coefficients at the normal
// (Ramamoorthi & Hanrahan 2001), Lambertian.
layout(push_constant, std430) uniform AmbientLightConstants {
    vec4 east;   // xyz: scene-space east, to turn normals into the SH's east-north-up frame
    vec4 north;  // xyz: scene-space north
    uvec4 size;
} pc;
#include "pixel.glsl"
#include "shading.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0, rgba32f) uniform readonly image2D normal;
layout(binding = 1, rgba32f) uniform readonly image2D albedo;
layout(binding = 2, rgba32f) uniform image2D hdr;
// A uniform block, not a storage buffer: every invocation reads the same nine coefficients, and
// a CPU driver gathers storage loads per lane (lavapipe at 1280x720: about 110 ms against 12 ms).
layout(binding = 3, std140) uniform Sh { vec4 sh[9]; };

vec3 sh_irradiance(vec3 n) {
    const float a0 = 3.14159265358979, a1 = 2.0 * 3.14159265358979 / 3.0, a2 = 3.14159265358979 / 4.0;
    vec3 e = sh[0].rgb * (a0 * 0.282095)
        + sh[1].rgb * (a1 * 0.488603 * n.y) + sh[2].rgb * (a1 * 0.488603 * n.z) + sh[3].rgb * (a1 * 0.488603 * n.x)
        + sh[4].rgb * (a2 * 1.092548 * n.x * n.y) + sh[5].rgb * (a2 * 1.092548 * n.y * n.z)
        + sh[6].rgb * (a2 * 0.315392 * (3.0 * n.z * n.z - 1.0)) + sh[7].rgb * (a2 * 1.092548 * n.x * n.z)
        + sh[8].rgb * (a2 * 0.546274 * (n.x * n.x - n.y * n.y));
    return max(e, vec3(0.0));
}

void main() {
    PIXEL_OR_RETURN(p)
    vec4 a = imageLoad(albedo, p);
    if (a.w == 0.0) return;  // background
    vec3 n = imageLoad(normal, p).xyz;
    vec3 n_enu = vec3(dot(n, pc.east.xyz), dot(n, pc.north.xyz), n.y);
    vec4 c = imageLoad(hdr, p);
    imageStore(hdr, p, vec4(c.rgb + ambient_term(a.rgb, sh_irradiance(n_enu) / 3.14159265358979), 1.0));
}
