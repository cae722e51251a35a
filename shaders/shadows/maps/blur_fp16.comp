#version 450
#extension GL_GOOGLE_include_directive : require
// Moments stored in half floats.
#define MOMENT_FORMAT rgba16f
#include "maps/blur.glsl"
