#version 450
#extension GL_GOOGLE_include_directive : require
// Step 1 of the exposure estimate's radix select (step 0: `exposure_high_bits.comp`): the low
// bits of the keys whose high bits are the median's, counted from the keys step 0 kept. It
// reads nothing else, and has a shader of its own so that llvmpipe does not run step 0's
// loads and classification masked beside it.
layout(push_constant, std430) uniform ExposureLowBitsConstants {
    uvec4 size;  // the frame's width and height
} pc;
#include "exposure_state.glsl"
layout(binding = 0, std430) buffer ExposureState { EXPOSURE_STATE_BLOCK } state;
// Four pixels' keys a texel, NO_KEY where a pixel is no candidate.
layout(binding = 1, rgba32ui) uniform readonly uimage2D keys;
layout(local_size_x = 8, local_size_y = 8) in;

// Four texels (16 pixels) an invocation, as step 0 takes its runs.
const int TEXELS_PER_INVOCATION = 4;

void main() {
    ivec2 run = ivec2(gl_GlobalInvocationID.xy);
    int texels = (int(pc.size.x) + 3) / 4;
    int first = run.x * TEXELS_PER_INVOCATION;
    if (first >= texels || run.y >= int(pc.size.y)) {
        return;
    }
    int last = min(first + TEXELS_PER_INVOCATION, texels);
    // Read once: a CPU driver loads storage buffers lane by lane.
    uint high_bin = state.high_bin;
    uint bin = NO_KEY, count = 0u;
    for (int t = first; t < last; ++t) {
        uvec4 quad = imageLoad(keys, ivec2(t, run.y));
        for (int i = 0; i < 4; ++i) {
            uint key = quad[i];
            if (key == NO_KEY || (key >> LOW_BITS) != high_bin) {
                continue;
            }
            uint low = key & (LOW_BINS - 1u);
            if (low != bin && count > 0u) {
                atomicAdd(state.low_bins[bin], count);
                count = 0u;
            }
            bin = low;
            count += 1u;
        }
    }
    if (count > 0u) {
        atomicAdd(state.low_bins[bin], count);
    }
}
