#version 450
#extension GL_GOOGLE_include_directive : require
// Occluded sky light on every pixel (include/ambient_elements.glsl).
#include "ambient_elements.glsl"
