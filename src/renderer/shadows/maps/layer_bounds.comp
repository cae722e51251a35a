#version 450
// Layer separation: one work group per cascade. A histogram of the caster depths in the
// cascade's tile (every `stride`-th texel each way; empty texels at depth 1 left out), then
// the layer bounds at its quantiles: the median for two layers ("medium bounding"), the
// quartiles for four. Uniform bounds when asked or when the tile is empty. Mirrors
// `shadows::maps::twin::filter::layer_bounds`.
#define BINS 256
layout(push_constant, std430) uniform LayerBoundsConstants {
    uvec4 size;  // tile size, layers, mode (0 uniform, 1 quantiles), stride
} pc;
layout(local_size_x = 256) in;
layout(binding = 0, r32f) uniform readonly image2D depth_map;
layout(binding = 1, std430) writeonly buffer LayerBounds { vec4 bounds[4]; };

shared uint hist[BINS];

void main() {
    uint c = gl_WorkGroupID.x, t = gl_LocalInvocationID.x;
    hist[t] = 0u;
    barrier();
    uint tile = pc.size.x, stride = max(pc.size.w, 1u), n = tile / stride;
    for (uint i = t; i < n * n; i += 256u) {
        ivec2 q = ivec2(int(c * tile + (i % n) * stride), int((i / n) * stride));
        float d = imageLoad(depth_map, q).r;
        if (d < 1.0) atomicAdd(hist[min(uint(d * float(BINS)), uint(BINS - 1))], 1u);
    }
    barrier();
    if (t == 0u) {
        uint layers = max(pc.size.y, 1u);
        uint total = 0u;
        for (int b = 0; b < BINS; ++b) total += hist[b];
        vec4 out_bounds = vec4(1.0);
        for (uint j = 1u; j < layers; ++j) {
            float bound = float(j) / float(layers);
            if (pc.size.z == 1u && total > 0u) {
                // The first bin at which the cumulative count reaches j / layers of the total.
                uint target = (total * j + layers - 1u) / layers, sum = 0u;
                for (int b = 0; b < BINS; ++b) {
                    sum += hist[b];
                    if (sum >= target) {
                        bound = float(b + 1) / float(BINS);
                        break;
                    }
                }
            }
            out_bounds[j - 1u] = bound;
        }
        bounds[c] = out_bounds;
    }
}
