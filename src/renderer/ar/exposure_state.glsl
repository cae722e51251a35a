#ifndef DAYLIT_EXPOSURE_STATE_GLSL
#define DAYLIT_EXPOSURE_STATE_GLSL
// The exposure state the reduction leaves (`renderer::ar::composition::ExposureState`). The
// median's key is found in two steps: its high HIGH_BITS bits, then the rest. Many high bins
// leave few keys to the second step (neighbouring pixels' keys mostly share their high bits,
// so the first step folds its atomics over runs of equal bins), and few low bins let the
// second step count in shared memory. Keep in step with `HIGH_BITS` in composition.rs.
#define HIGH_BITS 20u
#define LOW_BITS (32u - HIGH_BITS)
#define HIGH_BINS (1u << HIGH_BITS)
#define LOW_BINS (1u << LOW_BITS)
// The high bins summed by their top COARSE_BITS bits, counted beside them, so that the select
// finds the median's coarse bin from a few thousand counts and then walks one coarse bin's
// fine bins, rather than reading a million (storage loads a CPU driver gathers one by one).
#define COARSE_BITS 12u
#define COARSE_BINS (1u << COARSE_BITS)
#define FINE_PER_COARSE (HIGH_BINS / COARSE_BINS)
// A pixel's key where it is no candidate (a key is a non-negative float's bits: never this).
const uint NO_KEY = 0xffffffffu;
#define EXPOSURE_STATE_BLOCK                                                                    \
    uint candidates;     /* lit ground pixels with a key */                                     \
    uint real_pixels;                                                                           \
    uint object_pixels;                                                                         \
    uint high_bin;       /* the median key's high bits */                                       \
    uint rank_in_bin;    /* the median's rank among the keys with those high bits */           \
    uint exposure_bits;  /* the frame's exposure */                                             \
    uint estimated;      /* 1 where it came from the frame */                                   \
    uint pad;                                                                                   \
    uint high_bins[HIGH_BINS];                                                                  \
    uint low_bins[LOW_BINS];                                                                    \
    uint coarse_bins[COARSE_BINS];

#endif
