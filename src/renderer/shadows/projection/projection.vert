#version 450
#extension GL_GOOGLE_include_directive : require
// Planar projection shadows: the casters flattened onto the receiving plane along the sun with
// M = (pi . L) I - L pi^T (homogeneous light L = (l, 0)). The shadow wins the depth test against
// the surface it lies on by being drawn a hair nearer along each pixel's own view ray: its clip z
// scaled by 1 + 1e-4, which with the reversed, infinite projection (z_clip = near, depth =
// near / distance) is the point moved 1e-4 of its distance towards the camera. Lifting the plane
// instead would move the shadow across the image wherever the view grazes the ground (a 14 cm
// lift put a horizon view's shadows half a metre off). Casters below the plane are clipped (they
// would project "anti-shadows" upwards).
layout(push_constant, std430) uniform ProjectionConstants {
    mat4 view_projection_m;  // the camera's view-projection times M for the lifted plane
    vec4 plane;              // the receiving plane: n.xyz, d (n . x + d = 0)
    vec4 weight;             // x: this sample's weight (soft projection)
} pc;
#include "scene_vertex.glsl"

void main() {
    // Faces lying on the plane cannot shadow it (they would flatten onto themselves and darken,
    // say, the floor inside an open box that the sun reaches): what is within 1 mm of the plane
    // is clipped with what is below it.
    gl_ClipDistance[0] = dot(pc.plane.xyz, in_position) + pc.plane.w - 1e-3;
    precise vec4 clip = pc.view_projection_m * vec4(in_position, 1.0);
    clip.z *= 1.0 + 1e-4;
    gl_Position = clip;
}
