#version 450
#extension GL_GOOGLE_include_directive : require
// The sky-view LUT (`sky::lut::SkyLut::build`): the sky model at every texel's direction.
#define SKY_BINDING 0
#include "sky.glsl"
#define SKY_LUT_BINDING 1
#define SKY_LUT_ACCESS writeonly
#include "sky_lut.glsl"
layout(local_size_x = 8, local_size_y = 8) in;

void main() {
    uint i = gl_GlobalInvocationID.x, j = gl_GlobalInvocationID.y;
    uint width = uint(sky.lut.x), height = uint(sky.lut.y);
    if (i >= width || j >= height) return;
    sky_lut[j * width + i] = vec4(sky_radiance(sky_lut_direction(i, j)), 0.0);
}
