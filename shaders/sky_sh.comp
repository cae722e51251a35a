#version 450
#extension GL_GOOGLE_include_directive : require
// The sky's SH from the model per cell (`--sky-lut off`; include/sky_sh.glsl).
#include "sky_sh.glsl"
