#version 450
// The dispatch over one of HSM's lists (the marked cells, the lookups, the pixels left to
// PCF): groups of 64 over the count in word `pc.limits.y` of `counted`, spread over y past the
// limit in x (as `compute_pass::linear_groups`).
layout(push_constant, std430) uniform HsmListArgsConstants {
    uvec4 limits;  // x: most groups in x; y: the count's word
} pc;
layout(local_size_x = 1) in;
layout(binding = 0, std430) readonly buffer Counted { uint counted[]; };
layout(binding = 1, std430) writeonly buffer Args { uint args[]; };

void main() {
    uint groups = max((counted[pc.limits.y] + 63u) / 64u, 1u);
    uint x = min(groups, pc.limits.x);
    args[0] = x;
    args[1] = (groups + x - 1u) / x;
    args[2] = 1u;
}
