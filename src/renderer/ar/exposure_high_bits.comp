#version 450
#extension GL_GOOGLE_include_directive : require
// The exposure estimate's median, found exactly by a two-step radix select over the keys'
// bits (`ar::composite::estimate_exposure` takes the middle element of the sorted ratios).
// This is step 0: it counts every candidate's high bits, keeps each pixel's key for step 1
// (`exposure_low_bits.comp`, the low bits of the keys in the median's high bin: see
// exposure_state.glsl), counts the frame's real and virtual pixels, and keeps each pixel's
// kind for the composition (`composite.frag`), which then reads neither depth nor normal.
// `exposure_select.comp` finds the bin after each step.
//
// Each invocation takes a run of PIXELS_PER_INVOCATION pixels along a row and adds to a bin
// once per run of equal bins: neighbouring pixels' keys mostly share their high bits, and the
// atomics on one address are what such a histogram waits for. Its counts go to `partials`,
// which the select sums, rather than to atomics. (No subgroup operations and no shared memory:
// with either, llvmpipe runs this shader two to three times slower.) The two steps are two
// shaders: llvmpipe runs both sides of a branch on a push constant, masked.
layout(push_constant, std430) uniform ExposureHighBitsConstants {
    uvec4 size;  // the frame's width and height; z: 1 to estimate (else only count kinds)
} pc;
layout(binding = 0, r32ui) uniform readonly uimage2D camera_words;
layout(binding = 1, rgba32f) uniform readonly image2D srgb_tables;
layout(binding = 2, rgba32f) uniform readonly image2D with_hdr;
layout(binding = 3, r32f) uniform readonly image2D with_depth;
layout(binding = 4, rgba32f) uniform readonly image2D without_hdr;
layout(binding = 5, r32f) uniform readonly image2D without_depth;
layout(binding = 6, rgba32f) uniform readonly image2D without_normal;
#include "shading.glsl"
#include "composition.glsl"
#include "exposure_state.glsl"
layout(binding = 7, std430) buffer ExposureState { EXPOSURE_STATE_BLOCK } state;
// Each pixel's key (NO_KEY where it says nothing), which step 1 reads alone: four pixels'
// keys a texel, so each step touches it once per four pixels.
layout(binding = 8, rgba32ui) uniform writeonly uimage2D keys;
// The counts per invocation: real pixels, virtual pixels, candidates.
layout(binding = 9, rgba32ui) uniform writeonly uimage2D partials;
// Each invocation's pixels' kinds (`PixelKind`), two bits a pixel from the run's first.
layout(binding = 10, r32ui) uniform writeonly uimage2D kinds;
layout(local_size_x = 8, local_size_y = 8) in;

const int PIXELS_PER_INVOCATION = 16;

void main() {
    ivec2 run = ivec2(gl_GlobalInvocationID.xy);
    int first = run.x * PIXELS_PER_INVOCATION;
    if (first >= int(pc.size.x) || run.y >= int(pc.size.y)) {
        return;
    }
    int last = min(first + PIXELS_PER_INVOCATION, int(pc.size.x));
    bool estimate = pc.size.z == 1u;
    uint real = 0u, object = 0u, candidates = 0u;
    uint bin = NO_KEY, count = 0u;
    // Runs of equal coarse bins are longer than the fine runs.
    uint coarse = NO_KEY, coarse_count = 0u;
    uvec4 quad = uvec4(NO_KEY);
    uint run_kinds = 0u;
    for (int x = first; x < last; ++x) {
        ivec2 p = ivec2(x, run.y);
        uint kind = classify(imageLoad(with_depth, p).r, real_surface_depth(imageLoad(without_depth, p).r, imageLoad(without_normal, p).w));
        real += kind == KIND_REAL ? 1u : 0u;
        object += kind == KIND_OBJECT ? 1u : 0u;
        run_kinds |= kind << (2 * (x - first));
        uint pixel = uint(p.y) * pc.size.x + uint(x);
        uint key = NO_KEY;
        bool candidate = estimate && kind == KIND_REAL &&
            exposure_candidate(camera_pixel(pixel), imageLoad(with_hdr, p), imageLoad(without_hdr, p), key);
        quad[x & 3] = candidate ? key : NO_KEY;
        if (estimate && ((x & 3) == 3 || x == last - 1)) {
            imageStore(keys, ivec2(x >> 2, run.y), quad);
            quad = uvec4(NO_KEY);
        }
        if (!candidate) {
            continue;
        }
        candidates += 1u;
        uint high = key >> LOW_BITS;
        uint c = high / FINE_PER_COARSE;
        if (c != coarse && coarse_count > 0u) {
            atomicAdd(state.coarse_bins[coarse], coarse_count);
            coarse_count = 0u;
        }
        coarse = c;
        coarse_count += 1u;
        if (high != bin && count > 0u) {
            atomicAdd(state.high_bins[bin], count);
            count = 0u;
        }
        bin = high;
        count += 1u;
    }
    if (coarse_count > 0u) {
        atomicAdd(state.coarse_bins[coarse], coarse_count);
    }
    if (count > 0u) {
        atomicAdd(state.high_bins[bin], count);
    }
    imageStore(partials, run, uvec4(real, object, candidates, 0u));
    imageStore(kinds, run, uvec4(run_kinds));
}
