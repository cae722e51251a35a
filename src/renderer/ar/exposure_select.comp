#version 450
#extension GL_GOOGLE_include_directive : require
// After each step of `exposure_histogram.comp`: the bin that holds the median key (rank
// candidates / 2 of the sorted keys, as the twin's `select_nth_unstable`), found by one work
// group: each invocation sums 256 bins, the first walks the sums and then the bins.
layout(push_constant, std430) uniform ExposureSelectConstants {
    uvec4 step;     // x: 0 after the high bits, 1 after the low bits
    vec4 fallback;  // x: the exposure where no pixel says what it is
} pc;
#include "exposure_state.glsl"
layout(binding = 0, std430) buffer ExposureState { EXPOSURE_STATE_BLOCK } state;
layout(local_size_x = 256) in;

shared uint sums[256];

uint bin(uint b) {
    return pc.step.x == 0u ? state.high_bins[b] : state.low_bins[b];
}

void main() {
    uint t = gl_LocalInvocationIndex;
    uint total = 0u;
    for (uint b = t * 256u; b < t * 256u + 256u; ++b) {
        total += bin(b);
    }
    sums[t] = total;
    barrier();
    if (t != 0u) {
        return;
    }
    if (state.candidates == 0u) {
        // No lit ground in view: the fallback, and no bin matches in step 1.
        state.high_bin = 0xffffffffu;
        state.exposure_bits = floatBitsToUint(pc.fallback.x);
        state.estimated = 0u;
        return;
    }
    uint rank = pc.step.x == 0u ? state.candidates / 2u : state.rank_in_bin;
    uint segment = 0u;
    while (segment < 255u && rank >= sums[segment]) {
        rank -= sums[segment];
        segment += 1u;
    }
    uint b = segment * 256u;
    while (b < segment * 256u + 255u && rank >= bin(b)) {
        rank -= bin(b);
        b += 1u;
    }
    if (pc.step.x == 0u) {
        state.high_bin = b;
        state.rank_in_bin = rank;
    } else {
        state.exposure_bits = (state.high_bin << 16) | b;
        state.estimated = 1u;
    }
}
