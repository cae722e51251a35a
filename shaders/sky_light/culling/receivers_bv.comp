#version 450
#extension GL_GOOGLE_include_directive : require
// The bounding-volume mask (include/culling_receivers_triangles.glsl).
#define BOUNDING_VOLUME
#include "culling_receivers_triangles.glsl"
