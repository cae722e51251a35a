#version 450
#extension GL_GOOGLE_include_directive : require
// Adds direct sunlight, times the fraction of the sun each pixel sees (the shadow technique's
// visibility image).
layout(push_constant, std430) uniform SunShadingConstants {
    vec4 sun_direction;  // xyz: unit vector towards the sun, scene space
    vec4 sun_colour;     // rgb: E_sun / pi in the renderer's unit
    uvec4 size;
} pc;
#include "pixel.glsl"
#include "shading.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0, rgba32f) uniform readonly image2D normal;
layout(binding = 1, rgba32f) uniform readonly image2D albedo;
layout(binding = 2, rgba32f) uniform image2D hdr;
layout(binding = 3, r32f) uniform readonly image2D visibility;

void main() {
    PIXEL_OR_RETURN(p)
    vec4 a = imageLoad(albedo, p);
    if (a.w == 0.0) return;  // background
    vec3 n = imageLoad(normal, p).xyz;
    vec4 c = imageLoad(hdr, p);
    float v = imageLoad(visibility, p).r;
    imageStore(hdr, p, vec4(c.rgb + sun_term(a.rgb, n, pc.sun_direction.xyz, pc.sun_colour.rgb, v), 1.0));
}
