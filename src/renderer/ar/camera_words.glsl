// The camera frame's 8-bit RGB as words (`camera_words`, r32ui, which the includer declares).
#ifndef DAYLIT_CAMERA_WORDS_GLSL
#define DAYLIT_CAMERA_WORDS_GLSL

// The camera frame as the host wrote it, 8-bit RGB, three bytes a pixel, row by row, seen as
// 32-bit words laid out CAMERA_WORDS_PER_ROW to a row of `camera_words` (rows of pixels need
// not end on a word). An image, not a storage buffer: a CPU driver gathers storage-buffer
// loads lane by lane.
const uint CAMERA_WORDS_PER_ROW = 4096u;

uint camera_word(uint word) {
    return imageLoad(camera_words, ivec2(word % CAMERA_WORDS_PER_ROW, word / CAMERA_WORDS_PER_ROW)).r;
}

uvec3 camera_pixel(uint pixel) {
    uint first = 3u * pixel;
    uint word = first >> 2;
    // The pixel's three bytes lie in this word and perhaps the next.
    uint lo = camera_word(word);
    uint hi = (first & 3u) >= 2u ? camera_word(word + 1u) : 0u;
    uint shift = (first & 3u) * 8u;
    // 64 bits from the two words, shifted down to the pixel's first byte.
    uint bits = shift == 0u ? lo : (lo >> shift) | (hi << (32u - shift));
    return uvec3(bits & 0xffu, (bits >> 8) & 0xffu, (bits >> 16) & 0xffu);
}

#endif
