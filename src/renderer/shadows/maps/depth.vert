#version 450
#extension GL_GOOGLE_include_directive : require
// The casters seen from the sun: orthographic, into one cascade's tile of the depth atlas.
layout(push_constant, std430) uniform ShadowDepthConstants {
    mat4 world_to_clip;  // the cascade's world_to_map with u, v in -1..1
} pc;
#include "scene_vertex.glsl"

// What the alpha-tested variant of depth.frag reads.
layout(location = 0) out vec2 uv;
layout(location = 1) out float alpha;
layout(location = 2) flat out uint material;

void main() {
    uv = in_uv;
    alpha = in_alpha;
    material = in_material;
    gl_Position = pc.world_to_clip * vec4(in_position, 1.0);
}
