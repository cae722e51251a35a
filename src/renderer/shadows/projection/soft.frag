#version 450
// Soft projection: each light sample adds its weight where its flattened casters land.
layout(push_constant, std430) uniform ProjectionConstants {
    mat4 view_projection_m;
    vec4 plane;
    vec4 weight;
} pc;
layout(location = 0) out float shadow;

void main() {
    shadow = pc.weight.x;
}
