#version 450
// The culled gathers' dispatch: groups of 64 over the list, spread over y past the x limit
// (as `compute_pass::linear_groups`).
layout(push_constant, std430) uniform CullingArgsConstants {
    uvec4 limits;  // x: most groups in x
} pc;
layout(local_size_x = 1) in;
layout(binding = 0, std430) readonly buffer List { uint list[]; };
layout(binding = 1, std430) writeonly buffer Args { uint args[]; };

void main() {
    uint groups = max((list[0] + 63u) / 64u, 1u);
    uint x = min(groups, pc.limits.x);
    args[0] = x;
    args[1] = (groups + x - 1u) / x;
    args[2] = 1u;
}
