#version 450
#extension GL_GOOGLE_include_directive : require
// Adds the constant ambient term (pc.a.rgb) on surfaces.
#include "image_constants.glsl"
#include "shading.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0, rgba32f) uniform readonly image2D albedo;
layout(binding = 1, rgba32f) uniform image2D hdr;

void main() {
    PIXEL_OR_RETURN(p)
    vec4 a = imageLoad(albedo, p);
    if (a.w == 0.0) return;  // background
    vec4 c = imageLoad(hdr, p);
    imageStore(hdr, p, vec4(c.rgb + ambient_term(a.rgb, pc.a.rgb), 1.0));
}
