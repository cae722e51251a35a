#version 450
#extension GL_GOOGLE_include_directive : require
// AR's composition, one fragment a pixel of the presentable image: the camera pixel times
// r = L_with / L_without where a real surface is, the virtual objects' radiance times the
// frame's exposure where they are nearer, the camera pixel as it is elsewhere (the sky, what
// the scene does not model). The CPU twin is `ar::composite::composite_frame`.
layout(push_constant, std430) uniform CompositeConstants {
    vec4 exposure;  // x: the exposure when locked; y: 1 when the frame's estimate (state) decides
    uvec4 size;
    vec4 target_to_frame;  // the frame's pixel under a target pixel: (target - xy) * zw
} pc;
layout(binding = 0, r32ui) uniform readonly uimage2D camera_words;
layout(binding = 1, rgba32f) uniform readonly image2D srgb_tables;
layout(binding = 2, rgba32f) uniform readonly image2D with_hdr;
layout(binding = 3, rgba32f) uniform readonly image2D without_hdr;
#include "shading.glsl"
#include "composition.glsl"
#include "exposure_state.glsl"
layout(binding = 4, std430) readonly buffer ExposureState { EXPOSURE_STATE_BLOCK } state;
// Each pixel's kind, as the exposure histogram's first step classified it: two bits a pixel,
// a word for each run of KIND_RUN pixels along a row.
layout(binding = 5, r32ui) uniform readonly uimage2D kinds;
const int KIND_RUN = 16;
layout(location = 0) out vec4 colour;

void main() {
    // A window of the frame's size maps each pixel to itself: (x + 0.5) * 1 floors to x.
    ivec2 p = ivec2((gl_FragCoord.xy - pc.target_to_frame.xy) * pc.target_to_frame.zw);
    p = clamp(p, ivec2(0), ivec2(pc.size.xy) - 1);
    uint pixel = uint(p.y) * pc.size.x + uint(p.x);
    uvec3 camera = camera_pixel(pixel);
    uint kind = (imageLoad(kinds, ivec2(p.x / KIND_RUN, p.y)).r >> (2 * (p.x % KIND_RUN))) & 3u;
    // One encoding a pixel, of whatever it shows: a shader branch costs both sides on a CPU
    // driver (llvmpipe masks them), and decoding a code and encoding it again gives the code
    // back, so open ground and the background come back as the camera saw them.
    vec3 linear = decode8(camera);
    if (kind == KIND_REAL) {
        linear *= radiance_ratio(imageLoad(with_hdr, p), imageLoad(without_hdr, p));
    } else if (kind == KIND_OBJECT) {
        float e = pc.exposure.y > 0.5 ? uintBitsToFloat(state.exposure_bits) : pc.exposure.x;
        e = (is_finite(e) && e > 0.0) ? e : 0.0;
        vec3 o = imageLoad(with_hdr, p).rgb;
        o = vec3(is_finite(o.r) ? max(o.r, 0.0) : 0.0, is_finite(o.g) ? max(o.g, 0.0) : 0.0,
                 is_finite(o.b) ? max(o.b, 0.0) : 0.0);
        linear = o * e;
    }
    uvec3 out8 = encode8(linear);
    // The UNORM attachment stores code / 255 as the code itself.
    colour = vec4(vec3(out8) / 255.0, 1.0);
}
