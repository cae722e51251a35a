#version 450
#extension GL_GOOGLE_include_directive : require
// After each step of the histogram (`exposure_high_bits.comp`, `exposure_low_bits.comp`), one
// work group: after step 0 it sums the step's counts per invocation (`partials`) into the
// state; then, where there are candidates, it finds the bin that holds the median key (rank
// candidates / 2 of the sorted keys, as the twin's `select_nth_unstable`): each invocation
// sums a 256th of the bins (after step 0, of the coarse bins), the first walks the sums and
// then the bins (after step 0, the coarse bin's fine bins). Without candidates the exposure is
// the fallback.
layout(push_constant, std430) uniform ExposureSelectConstants {
    uvec4 step;     // x: 0 after the high bits, 1 after the low bits
    vec4 fallback;  // x: the exposure where no pixel says what it is
} pc;
#include "exposure_state.glsl"
layout(binding = 0, std430) buffer ExposureState { EXPOSURE_STATE_BLOCK } state;
layout(binding = 1, rgba32ui) uniform readonly uimage2D partials;
layout(local_size_x = 256) in;

shared uint sums[256];
shared uvec3 counts[256];

// What each invocation sums a 256th of: the coarse bins after step 0, the low bins after 1.
uint bins() {
    return pc.step.x == 0u ? COARSE_BINS : LOW_BINS;
}

uint bin(uint b) {
    return pc.step.x == 0u ? state.coarse_bins[b] : state.low_bins[b];
}

void main() {
    uint t = gl_LocalInvocationIndex;
    if (pc.step.x == 0u) {
        ivec2 size = imageSize(partials);
        uvec3 c = uvec3(0u);
        for (int i = int(t); i < size.x * size.y; i += 256) {
            c += imageLoad(partials, ivec2(i % size.x, i / size.x)).xyz;
        }
        counts[t] = c;
    }
    uint total = 0u;
    uint per = bins() / 256u;
    for (uint b = t * per; b < t * per + per; ++b) {
        total += bin(b);
    }
    sums[t] = total;
    barrier();
    if (t != 0u) {
        return;
    }
    if (pc.step.x == 0u) {
        uvec3 c = uvec3(0u);
        for (uint i = 0u; i < 256u; ++i) {
            c += counts[i];
        }
        state.real_pixels = c.x;
        state.object_pixels = c.y;
        state.candidates = c.z;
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
    uint b = segment * per;
    while (b < segment * per + per - 1u && rank >= bin(b)) {
        rank -= bin(b);
        b += 1u;
    }
    if (pc.step.x == 0u) {
        // Within the coarse bin, its fine bins.
        uint fine = b * FINE_PER_COARSE;
        while (fine < b * FINE_PER_COARSE + FINE_PER_COARSE - 1u && rank >= state.high_bins[fine]) {
            rank -= state.high_bins[fine];
            fine += 1u;
        }
        state.high_bin = fine;
        state.rank_in_bin = rank;
    } else {
        state.exposure_bits = (state.high_bin << LOW_BITS) | b;
        state.estimated = 1u;
    }
}
