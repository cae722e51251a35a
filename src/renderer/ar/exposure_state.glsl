#ifndef DAYLIT_EXPOSURE_STATE_GLSL
#define DAYLIT_EXPOSURE_STATE_GLSL
// The exposure state the reduction leaves (`renderer::ar::composition::ExposureState`).
#define EXPOSURE_STATE_BLOCK                                                                    \
    uint candidates;     /* lit ground pixels with a key */                                     \
    uint real_pixels;                                                                           \
    uint object_pixels;                                                                         \
    uint high_bin;       /* the median key's high 16 bits */                                    \
    uint rank_in_bin;    /* the median's rank among the keys with those high bits */           \
    uint exposure_bits;  /* the frame's exposure */                                             \
    uint estimated;      /* 1 where it came from the frame */                                   \
    uint pad;                                                                                   \
    uint high_bins[65536];                                                                      \
    uint low_bins[65536];

#endif
