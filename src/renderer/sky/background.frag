#version 450
#extension GL_GOOGLE_include_directive : require
// variant lut: SKY_LUT_LOOKUP
// The sky and the sun disc behind the geometry, drawn by a full-screen triangle that the depth
// test keeps to the pixels the G-buffer left at the far plane, so covered pixels cost nothing.
// With SKY_LUT_LOOKUP the sky comes from the sky-view LUT through the sampler's bilinear filter;
// the sun disc stays analytic. background.comp is the same over every pixel, for comparison.
#include "view_constants.glsl"
#define SKY_BINDING 0
#include "sky.glsl"
#ifdef SKY_LUT_LOOKUP
#define SKY_LUT_TEXTURE_BINDING 1
#define SKY_LUT_SAMPLER_BINDING 2
#include "sky_lut.glsl"
#define SKY(v) sky_lut_radiance(v)
#else
#define SKY(v) sky_radiance(v)
#endif
layout(early_fragment_tests) in;
layout(location = 0) out vec4 hdr;

void main() {
    // gl_FragCoord is the pixel's centre, p + 0.5, as `primary_ray` takes it.
    vec3 v = scene_to_enu(primary_ray(ivec2(gl_FragCoord.xy)));
    hdr = vec4(SKY(v) + sun_disc(v), 1.0);
}
