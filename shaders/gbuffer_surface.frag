#version 450
#extension GL_GOOGLE_include_directive : require
// The G-buffer with the surface attachment the occluded sky light looks its elements up in.
#define GBUFFER_SURFACE
#include "gbuffer_frag.glsl"
