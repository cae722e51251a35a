#version 450
#extension GL_GOOGLE_include_directive : require
// Occluded sky light plus radiosity's bounce on every pixel (include/ambient_elements.glsl).
#define BOUNCE
#include "ambient_elements.glsl"
