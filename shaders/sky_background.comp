#version 450
#extension GL_GOOGLE_include_directive : require
// Background radiance where no surface was hit (pc.a.rgb), zero elsewhere: starts the HDR image.
#include "image_constants.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0, r32f) uniform readonly image2D view_depth;
layout(binding = 1, rgba32f) uniform writeonly image2D hdr;

void main() {
    PIXEL_OR_RETURN(p)
    bool surface = imageLoad(view_depth, p).r > 0.0;
    imageStore(hdr, p, vec4(surface ? vec3(0.0) : pc.a.rgb, 1.0));
}
