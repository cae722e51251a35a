#version 450
#extension GL_GOOGLE_include_directive : require
// variant lut: SKY_LUT_LOOKUP
// The sky and the sun disc behind the geometry: starts the HDR image (zero on surfaces). With
// SKY_LUT_LOOKUP the sky comes from the sky-view LUT; the sun disc stays analytic.
#include "view_constants.glsl"
#define SKY_BINDING 2
#include "sky.glsl"
#ifdef SKY_LUT_LOOKUP
#define SKY_LUT_BINDING 3
#define SKY_LUT_ACCESS readonly
#include "sky_lut.glsl"
#define SKY(v) sky_lut_radiance(v)
#else
#define SKY(v) sky_radiance(v)
#endif
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0, r32f) uniform readonly image2D view_depth;
layout(binding = 1, rgba32f) uniform writeonly image2D hdr;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (p.x >= int(pc.size.x) || p.y >= int(pc.size.y)) return;
    vec3 c = vec3(0.0);
    if (imageLoad(view_depth, p).r <= 0.0) {
        vec3 v = scene_to_enu(primary_ray(p));
        c = SKY(v) + sun_disc(v);
    }
    imageStore(hdr, p, vec4(c, 1.0));
}
