#version 450
#extension GL_GOOGLE_include_directive : require
// Radiosity's gather over every element side (include/radiosity_gather.glsl).
#include "radiosity_gather.glsl"
