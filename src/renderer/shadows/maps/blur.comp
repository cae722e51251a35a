#version 450
#extension GL_GOOGLE_include_directive : require
// variant fp16: MOMENT_FORMAT=rgba16f
// One direction of the separable Gaussian blur of the moments, kept inside each tile (cascade,
// layer) so no tile bleeds into its neighbour. Mirrors `shadows::maps::twin::filter::blur`.
#ifndef MOMENT_FORMAT
#define MOMENT_FORMAT rgba32f
#endif
layout(push_constant, std430) uniform BlurConstants {
    uvec4 size;      // atlas width, atlas height, tile size, radius (taps on each side)
    vec4 direction;  // xy: (1, 0) or (0, 1); z: sigma (texels)
} pc;
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0, MOMENT_FORMAT) uniform readonly image2D src;
layout(binding = 1, MOMENT_FORMAT) uniform writeonly image2D dst;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (p.x >= int(pc.size.x) || p.y >= int(pc.size.y)) return;
    int tile = int(pc.size.z), r = int(pc.size.w);
    ivec2 origin = (p / tile) * tile;
    ivec2 dir = ivec2(pc.direction.xy);
    float sigma = pc.direction.z;
    float total = 0.0;
    for (int k = -r; k <= r; ++k) total += exp(-float(k * k) / (2.0 * sigma * sigma));
    vec4 sum = vec4(0.0);
    for (int k = -r; k <= r; ++k) {
        float w = exp(-float(k * k) / (2.0 * sigma * sigma)) / total;
        ivec2 q = clamp(p + dir * k, origin, origin + ivec2(tile - 1));
        sum += w * imageLoad(src, q);
    }
    imageStore(dst, p, sum);
}
