#version 450
#extension GL_GOOGLE_include_directive : require
// The visibility AOV when no shadow technique runs: the whole sun is visible everywhere.
#include "image_constants.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0, r32f) uniform writeonly image2D visibility;

void main() {
    PIXEL_OR_RETURN(p)
    imageStore(visibility, p, vec4(1.0));
}
