#version 450
#extension GL_GOOGLE_include_directive : require
// The sky evaluated per pixel (`--sky-lut off`; include/sky_background.glsl).
#include "sky_background.glsl"
