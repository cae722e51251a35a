#version 450
#extension GL_GOOGLE_include_directive : require
// Planar projection shadows: the casters flattened onto the receiving plane along the sun with
// M = (pi . L) I - L pi^T (homogeneous light L = (l, 0)), the plane lifted by a hair so the
// shadow wins the depth test against the surface it lies on. Casters below the plane are clipped
// (they would project "anti-shadows" upwards).
layout(push_constant, std430) uniform ProjectionConstants {
    mat4 view_projection_m;  // the camera's view-projection times M for the lifted plane
    vec4 plane;              // the receiving plane: n.xyz, d (n . x + d = 0)
    vec4 weight;             // x: this sample's weight (soft projection)
} pc;
#include "scene_vertex.glsl"

void main() {
    gl_ClipDistance[0] = dot(pc.plane.xyz, in_position) + pc.plane.w;
    precise vec4 clip = pc.view_projection_m * vec4(in_position, 1.0);
    gl_Position = clip;
}
