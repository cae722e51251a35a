#version 450
#extension GL_GOOGLE_include_directive : require
// Step 1 of the exposure estimate's radix select (step 0: `exposure_high_bits.comp`): the low
// bits of the keys whose high bits are the median's, counted from the keys step 0 kept. It
// reads nothing else, and has a shader of its own so that llvmpipe does not run step 0's
// loads and classification masked beside it.
//
// The keys in the median's high bin are many (neighbouring ground pixels see nearly the same
// ratio) and spread over few low bins: atomics on the state's bins from every core would wait
// on each other. Each work group counts a band of rows into its own bins in shared memory and
// adds the bins it filled to the state's once.
layout(push_constant, std430) uniform ExposureLowBitsConstants {
    uvec4 size;  // the frame's width and height
} pc;
#include "exposure_state.glsl"
layout(binding = 0, std430) buffer ExposureState { EXPOSURE_STATE_BLOCK } state;
// Four pixels' keys a texel, NO_KEY where a pixel is no candidate.
layout(binding = 1, rgba32ui) uniform readonly uimage2D keys;
layout(local_size_x = 64) in;

shared uint bins[LOW_BINS];

void main() {
    uint t = gl_LocalInvocationIndex;
    for (uint b = t; b < LOW_BINS; b += 64u) {
        bins[b] = 0u;
    }
    barrier();
    // Read once: a CPU driver loads storage buffers lane by lane.
    uint high_bin = state.high_bin;
    int texels = (int(pc.size.x) + 3) / 4;
    int bands = int(gl_NumWorkGroups.y);
    int rows = (int(pc.size.y) + bands - 1) / bands;
    int y0 = int(gl_WorkGroupID.y) * rows;
    int y1 = min(y0 + rows, int(pc.size.y));
    for (int y = y0; y < y1; ++y) {
        for (int x = int(t); x < texels; x += 64) {
            uvec4 quad = imageLoad(keys, ivec2(x, y));
            for (int i = 0; i < 4; ++i) {
                if (quad[i] != NO_KEY && (quad[i] >> LOW_BITS) == high_bin) {
                    atomicAdd(bins[quad[i] & (LOW_BINS - 1u)], 1u);
                }
            }
        }
    }
    barrier();
    for (uint b = t; b < LOW_BINS; b += 64u) {
        uint count = bins[b];
        if (count > 0u) {
            atomicAdd(state.low_bins[b], count);
        }
    }
}
