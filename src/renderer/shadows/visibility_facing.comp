#version 450
#extension GL_GOOGLE_include_directive : require
// The visibility image before any occlusion: 1 where the surface's geometric normal (on the
// camera's side) faces the sun, 0 where it faces away (the sun lights it from behind), 1 on
// the sky. Shadow techniques then clear the pixels their occluders hide. The CPU twin computes
// the same sign from the same f32 normal with the same operations (src/cpu/shadow.rs).
layout(push_constant, std430) uniform VisibilityFacingConstants {
    vec4 sun_direction;  // xyz: unit vector towards the sun, scene space; w: 1 if above the horizon
    uvec4 size;
} pc;
#include "pixel.glsl"
#include "facing.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0, rgba32f) uniform readonly image2D geometric_normal;
layout(binding = 1, r32f) uniform writeonly image2D visibility;

void main() {
    PIXEL_OR_RETURN(p)
    vec4 g = imageLoad(geometric_normal, p);
    imageStore(visibility, p, vec4(facing_visibility(g, pc.sun_direction)));
}
