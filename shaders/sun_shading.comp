#version 450
#extension GL_GOOGLE_include_directive : require
// Adds direct sunlight: pc.a.xyz is the unit vector towards the sun, pc.b.rgb its colour.
#include "image_constants.glsl"
#include "shading.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0, rgba32f) uniform readonly image2D normal;
layout(binding = 1, rgba32f) uniform readonly image2D albedo;
layout(binding = 2, rgba32f) uniform image2D hdr;

void main() {
    PIXEL_OR_RETURN(p)
    vec4 a = imageLoad(albedo, p);
    if (a.w == 0.0) return;  // background
    vec3 n = imageLoad(normal, p).xyz;
    vec4 c = imageLoad(hdr, p);
    imageStore(hdr, p, vec4(c.rgb + sun_term(a.rgb, n, pc.a.xyz, pc.b.rgb, 1.0), 1.0));
}
