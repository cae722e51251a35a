#version 450
#extension GL_GOOGLE_include_directive : require
// The sky's SH from the sky-view LUT (include/sky_sh.glsl).
#define SKY_LUT_LOOKUP
#include "sky_sh.glsl"
