#version 450
// The casters seen from the sun: orthographic, into one cascade's tile of the depth atlas.
layout(push_constant, std430) uniform ShadowDepthConstants {
    mat4 world_to_clip;  // the cascade's world_to_map with u, v in -1..1
} pc;
layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;   // unused: the scene's vertex layout
layout(location = 2) in vec3 in_albedo;   // unused

void main() {
    gl_Position = pc.world_to_clip * vec4(in_position, 1.0);
}
