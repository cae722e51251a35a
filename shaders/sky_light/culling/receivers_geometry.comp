#version 450
#extension GL_GOOGLE_include_directive : require
// The geometry mask (include/culling_receivers_triangles.glsl).
#include "culling_receivers_triangles.glsl"
