#version 450
#extension GL_GOOGLE_include_directive : require
// The camera frame's lens distortion taken out on the GPU: each output pixel samples
// (bilinearly) where the lens put its ray; outside the frame is black. Four pixels an
// invocation, so that it writes three whole words of the packed RGB (`camera_words.glsl`).
// The CPU twin is `ar::calibration::Distortion::undistort_image`.
layout(local_size_x = 64) in;
layout(push_constant, std430) uniform UndistortConstants {
    vec4 radial;      // k1, k2, k3
    vec4 tangential;  // p1, p2
    vec4 intrinsics;  // fx, fy, cx, cy (pixels)
    uvec4 size;       // width, height, pixels
} pc;
layout(binding = 0, r32ui) uniform readonly uimage2D camera_words;
layout(binding = 1, r32ui) uniform writeonly uimage2D undistorted_words;
#include "camera_words.glsl"
#include "dispatch.glsl"

// `Distortion::distort`: where the lens puts the ideal normalised point.
vec2 distort(vec2 p) {
    float r2 = dot(p, p);
    float radial = 1.0 + r2 * (pc.radial.x + r2 * (pc.radial.y + r2 * pc.radial.z));
    float p1 = pc.tangential.x, p2 = pc.tangential.y;
    return vec2(p.x * radial + 2.0 * p1 * p.x * p.y + p2 * (r2 + 2.0 * p.x * p.x),
                p.y * radial + p1 * (r2 + 2.0 * p.y * p.y) + 2.0 * p2 * p.x * p.y);
}

vec3 source(uint x, uint y) {
    return vec3(camera_pixel(y * pc.size.x + x));
}

// One output pixel: `remap` and `bilinear` of the twin.
uvec3 undistorted(uint pixel) {
    uint col = pixel % pc.size.x, row = pixel / pc.size.x;
    vec2 f = pc.intrinsics.xy, c = pc.intrinsics.zw;
    vec2 ideal = (vec2(col, row) + 0.5 - c) / f;
    vec2 uv = distort(ideal) * f + c - 0.5;
    float w1 = float(pc.size.x - 1u), h1 = float(pc.size.y - 1u);
    if (!(uv.x >= 0.0 && uv.y >= 0.0 && uv.x <= w1 && uv.y <= h1)) {
        return uvec3(0u);
    }
    uvec2 p0 = uvec2(floor(uv));
    uvec2 p1 = min(p0 + 1u, pc.size.xy - 1u);
    vec2 t = uv - vec2(p0);
    vec3 top = source(p0.x, p0.y) * (1.0 - t.x) + source(p1.x, p0.y) * t.x;
    vec3 bottom = source(p0.x, p1.y) * (1.0 - t.x) + source(p1.x, p1.y) * t.x;
    // The twin rounds half away from zero; these are never negative.
    return uvec3(clamp(floor(top * (1.0 - t.y) + bottom * t.y + 0.5), 0.0, 255.0));
}

void main() {
    uint group = linear_invocation(64u);
    uint first = 4u * group;
    if (first >= pc.size.z) {
        return;
    }
    uint bytes[12];
    for (uint j = 0u; j < 4u; j++) {
        uvec3 rgb = first + j < pc.size.z ? undistorted(first + j) : uvec3(0u);
        bytes[3u * j] = rgb.r;
        bytes[3u * j + 1u] = rgb.g;
        bytes[3u * j + 2u] = rgb.b;
    }
    for (uint k = 0u; k < 3u; k++) {
        uint word = bytes[4u * k] | (bytes[4u * k + 1u] << 8) | (bytes[4u * k + 2u] << 16) | (bytes[4u * k + 3u] << 24);
        uint at = 3u * group + k;
        imageStore(undistorted_words, ivec2(at % CAMERA_WORDS_PER_ROW, at / CAMERA_WORDS_PER_ROW), uvec4(word));
    }
}
