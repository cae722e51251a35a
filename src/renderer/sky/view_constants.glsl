// Push constants of passes that need camera rays in east-north-up; mirrors `ViewConstants` in
// src/renderer/sky.rs.
layout(push_constant, std430) uniform ViewConstants {
    vec4 right;      // camera axes in scene space
    vec4 up;
    vec4 forward;
    vec4 intrinsics; // fx, fy, cx, cy in pixels
    vec4 east;       // scene-space east and north (from the heading of north); up is +Y
    vec4 north;
    uvec4 size;      // width, height
} pc;

vec3 scene_to_enu(vec3 v) {
    return vec3(dot(v, pc.east.xyz), dot(v, pc.north.xyz), v.y);
}

// Unit direction through the centre of pixel p, as `Camera::primary_ray` computes it.
vec3 primary_ray(ivec2 p) {
    float x = (float(p.x) + 0.5 - pc.intrinsics.z) / pc.intrinsics.x;
    float y = -(float(p.y) + 0.5 - pc.intrinsics.w) / pc.intrinsics.y;
    return normalize(pc.forward.xyz + x * pc.right.xyz + y * pc.up.xyz);
}
