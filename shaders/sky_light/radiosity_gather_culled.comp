#version 450
#extension GL_GOOGLE_include_directive : require
// Radiosity's gather over the sides radiosity caster culling kept (include/radiosity_gather.glsl).
#define CULLED
#include "radiosity_gather.glsl"
