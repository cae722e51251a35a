#version 450
#extension GL_GOOGLE_include_directive : require
// Each element's occluded sky irradiance under this frame's sky: E = max(Σ T_k L_k, 0)
// (`sky_light::occlusion::twin::irradiance`). Cheap, so it runs every frame the sky light is drawn.
layout(push_constant, std430) uniform ElementIrradianceConstants {
    uvec4 counts;  // x: elements, both sides
} pc;
#include "dispatch.glsl"
layout(local_size_x = 64) in;
layout(binding = 0, std430) readonly buffer Transfer { float transfer[]; };
layout(binding = 1, std430) readonly buffer Sh { vec4 sh[9]; };
layout(binding = 2, std430) writeonly buffer Irradiance { vec4 irradiance[]; };

void main() {
    uint k = linear_invocation(64u);
    if (k >= pc.counts.x) return;
    vec3 e = vec3(0.0);
    for (uint c = 0u; c < 9u; c++) e += sh[c].rgb * transfer[9u * k + c];
    irradiance[k] = vec4(max(e, vec3(0.0)), 0.0);
}
