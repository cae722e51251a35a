#version 450
#extension GL_GOOGLE_include_directive : require
// The exposure estimate's median, found exactly by a two-step radix select over the keys'
// bits (`ar::composite::estimate_exposure` takes the middle element of the sorted ratios):
// step 0 counts every candidate's high 16 bits (and the frame's real and virtual pixels),
// step 1 the low 16 bits of the candidates in the median's high bin. `exposure_select.comp`
// finds the bin after each step.
layout(push_constant, std430) uniform ExposureHistogramConstants {
    uvec4 step;  // x: 0 the high bits, 1 the low bits; y: 1 to estimate (else only count kinds)
    uvec4 size;
} pc;
layout(binding = 0, std430) readonly buffer CameraFrame { uint camera_words[]; };
layout(binding = 1, std430) readonly buffer SrgbTables {
    float srgb_decode_table[256];
    float srgb_thresholds[256];
};
layout(binding = 2, rgba32f) uniform readonly image2D with_hdr;
layout(binding = 3, r32f) uniform readonly image2D with_depth;
layout(binding = 4, rgba32f) uniform readonly image2D without_hdr;
layout(binding = 5, r32f) uniform readonly image2D without_depth;
#include "composition.glsl"
#include "exposure_state.glsl"
layout(binding = 6, std430) buffer ExposureState { EXPOSURE_STATE_BLOCK } state;
layout(local_size_x = 8, local_size_y = 8) in;

// One global atomic per work group for each count.
shared uint group_real, group_object, group_candidates;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (gl_LocalInvocationIndex == 0u) {
        group_real = 0u;
        group_object = 0u;
        group_candidates = 0u;
    }
    barrier();
    if (p.x < int(pc.size.x) && p.y < int(pc.size.y)) {
        uint kind = classify(imageLoad(with_depth, p).r, imageLoad(without_depth, p).r);
        if (pc.step.x == 0u && kind == KIND_REAL) {
            atomicAdd(group_real, 1u);
        } else if (pc.step.x == 0u && kind == KIND_OBJECT) {
            atomicAdd(group_object, 1u);
        }
        uint key;
        uint pixel = uint(p.y) * pc.size.x + uint(p.x);
        if (pc.step.y == 1u && kind == KIND_REAL &&
            exposure_candidate(camera_pixel(pixel), imageLoad(with_hdr, p), imageLoad(without_hdr, p), key)) {
            if (pc.step.x == 0u) {
                atomicAdd(group_candidates, 1u);
                atomicAdd(state.high_bins[key >> 16], 1u);
            } else if ((key >> 16) == state.high_bin) {
                atomicAdd(state.low_bins[key & 0xffffu], 1u);
            }
        }
    }
    barrier();
    if (gl_LocalInvocationIndex == 0u && pc.step.x == 0u) {
        atomicAdd(state.real_pixels, group_real);
        atomicAdd(state.object_pixels, group_object);
        atomicAdd(state.candidates, group_candidates);
    }
}
