#version 450
#extension GL_GOOGLE_include_directive : require
// The exposure estimate's median, found exactly by a two-step radix select over the keys'
// bits (`ar::composite::estimate_exposure` takes the middle element of the sorted ratios):
// step 0 counts every candidate's high bits and keeps each pixel's key, step 1 counts the low
// bits of the keys in the median's high bin (`exposure_state.glsl`); `exposure_select.comp`
// finds the bin after each step. Step 0 also counts the frame's real and virtual pixels.
//
// Each invocation takes a run of PIXELS_PER_INVOCATION pixels along a row and adds to a bin
// once per run of equal bins: neighbouring pixels' keys mostly share their high bits, and the
// atomics on one address are what such a histogram waits for. Its counts go to `partials`,
// which the select sums, rather than to atomics. (No subgroup operations and no shared memory:
// with either, llvmpipe runs this shader two to three times slower.)
layout(push_constant, std430) uniform ExposureHistogramConstants {
    uvec4 step;  // x: 0 the high bits, 1 the low bits; y: 1 to estimate (else only count kinds)
    uvec4 size;  // the frame's width and height
} pc;
layout(binding = 0, r32ui) uniform readonly uimage2D camera_words;
layout(binding = 1, r32f) uniform readonly image2D srgb_tables;
layout(binding = 2, rgba32f) uniform readonly image2D with_hdr;
layout(binding = 3, r32f) uniform readonly image2D with_depth;
layout(binding = 4, rgba32f) uniform readonly image2D without_hdr;
layout(binding = 5, r32f) uniform readonly image2D without_depth;
layout(binding = 6, rgba32f) uniform readonly image2D without_normal;
#include "shading.glsl"
#include "composition.glsl"
#include "exposure_state.glsl"
layout(binding = 7, std430) buffer ExposureState { EXPOSURE_STATE_BLOCK } state;
// Each pixel's key from step 0 (NO_KEY where it says nothing), which step 1 reads alone: four
// pixels' keys a texel, so each step touches it once per four pixels.
layout(binding = 8, rgba32ui) uniform uimage2D keys;
// Step 0's counts per invocation: real pixels, virtual pixels, candidates.
layout(binding = 9, rgba32ui) uniform writeonly uimage2D partials;
layout(local_size_x = 8, local_size_y = 8) in;

const uint NO_KEY = 0xffffffffu;
const int PIXELS_PER_INVOCATION = 16;

void main() {
    ivec2 run = ivec2(gl_GlobalInvocationID.xy);
    int first = run.x * PIXELS_PER_INVOCATION;
    if (first >= int(pc.size.x) || run.y >= int(pc.size.y)) {
        return;
    }
    int last = min(first + PIXELS_PER_INVOCATION, int(pc.size.x));
    uint real = 0u, object = 0u, candidates = 0u;
    uint bin = NO_KEY, count = 0u;
    // Step 0 also counts runs of equal coarse bins (longer than the fine runs).
    uint coarse = NO_KEY, coarse_count = 0u;
    // Read once: a CPU driver loads storage buffers lane by lane.
    uint high_bin = pc.step.x == 1u ? state.high_bin : 0u;
    uvec4 quad = uvec4(NO_KEY);
    for (int x = first; x < last; ++x) {
        ivec2 p = ivec2(x, run.y);
        ivec2 texel = ivec2(x >> 2, run.y);
        uint key = NO_KEY;
        if (pc.step.x == 1u) {
            if ((x & 3) == 0) {
                quad = imageLoad(keys, texel);
            }
            key = quad[x & 3];
            key = (key != NO_KEY && (key >> LOW_BITS) == high_bin) ? key & (LOW_BINS - 1u) : NO_KEY;
        } else {
            uint kind = classify(imageLoad(with_depth, p).r, real_surface_depth(imageLoad(without_depth, p).r, imageLoad(without_normal, p).w));
            real += kind == KIND_REAL ? 1u : 0u;
            object += kind == KIND_OBJECT ? 1u : 0u;
            uint pixel = uint(p.y) * pc.size.x + uint(x);
            bool candidate = pc.step.y == 1u && kind == KIND_REAL &&
                exposure_candidate(camera_pixel(pixel), imageLoad(with_hdr, p), imageLoad(without_hdr, p), key);
            quad[x & 3] = candidate ? key : NO_KEY;
            if (pc.step.y == 1u && ((x & 3) == 3 || x == last - 1)) {
                imageStore(keys, texel, quad);
                quad = uvec4(NO_KEY);
            }
            candidates += candidate ? 1u : 0u;
            key = candidate ? key >> LOW_BITS : NO_KEY;
        }
        if (key == NO_KEY) {
            continue;
        }
        if (pc.step.x == 0u) {
            uint c = key / FINE_PER_COARSE;
            if (c != coarse && coarse_count > 0u) {
                atomicAdd(state.coarse_bins[coarse], coarse_count);
                coarse_count = 0u;
            }
            coarse = c;
            coarse_count += 1u;
        }
        if (key != bin && count > 0u) {
            if (pc.step.x == 0u) {
                atomicAdd(state.high_bins[bin], count);
            } else {
                atomicAdd(state.low_bins[bin], count);
            }
            count = 0u;
        }
        bin = key;
        count += 1u;
    }
    if (coarse_count > 0u) {
        atomicAdd(state.coarse_bins[coarse], coarse_count);
    }
    if (count > 0u) {
        if (pc.step.x == 0u) {
            atomicAdd(state.high_bins[bin], count);
        } else {
            atomicAdd(state.low_bins[bin], count);
        }
    }
    if (pc.step.x == 0u) {
        imageStore(partials, run, uvec4(real, object, candidates, 0u));
    }
}
