#version 450
#extension GL_GOOGLE_include_directive : require
// Silhouette extraction, per triangle, step 1: classify every triangle of the visible casters
// once into a table (+1 faces the sun, -1 away, 0 in its plane or culled).
#include "volumes.glsl"
#include "dispatch.glsl"
layout(local_size_x = 64) in;
layout(binding = 0, std430) readonly buffer Frame { VolumeFrame frame; };
layout(binding = 1, std430) readonly buffer Positions { vec4 positions[]; };
#include "volume_facing.glsl"
layout(binding = 2, std430) readonly buffer Triangles { uvec4 triangles[]; };
layout(binding = 3, std430) readonly buffer States { CasterState states[]; };
layout(binding = 4, std430) writeonly buffer Facing { int facing[]; };

void main() {
    uint t = linear_invocation(64u);
    if (t >= frame.sizes.z) return;
    uvec4 tri = triangles[t];
    facing[t] = states[tri.w].mode == MODE_CULLED ? 0 : triangle_facing(tri.x, tri.y, tri.z, frame.to_sun.xyz);
}
