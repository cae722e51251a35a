#version 450
#extension GL_GOOGLE_include_directive : require
// The sky sampled from the sky-view LUT (include/sky_background.glsl).
#define SKY_LUT_LOOKUP
#include "sky_background.glsl"
