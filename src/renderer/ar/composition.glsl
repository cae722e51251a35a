// AR's differential composition, per pixel; mirrors src/ar/composite.rs line for line (the
// classification by depth, the ratio r = L_with / L_without, the exposure estimate's
// candidates and the 8-bit sRGB tables). Keep the two in step. The includer declares the
// camera frame (`camera_words`, r32ui: camera_words.glsl) and the sRGB tables (`srgb_tables`,
// rgba32f), and includes shading.glsl.
#ifndef DAYLIT_COMPOSITION_GLSL
#define DAYLIT_COMPOSITION_GLSL

// `PixelKind`.
const uint KIND_REAL = 0u;
const uint KIND_OBJECT = 1u;
const uint KIND_BACKGROUND = 2u;

// Where the two renderings' depths agree to this fraction, they see the same surface.
const float SAME_SURFACE = 1e-3;

bool is_finite(float x) {
    return !(isnan(x) || isinf(x));
}

float finite_or_zero(float x) {
    return is_finite(x) ? x : 0.0;
}

// The depth the rendering without the virtual objects gives a pixel, 0 where what it sees is
// a virtual object's surface (its G-buffer normal's w is 2 there, where it lights the G-buffer
// of the rendering with them).
float real_surface_depth(float depth, float normal_w) {
    return normal_w > 1.5 ? 0.0 : depth;
}

uint classify(float with_depth, float without_depth) {
    float d1 = finite_or_zero(with_depth);
    float d0 = finite_or_zero(without_depth);
    if (d1 > 0.0 && d0 > 0.0 && abs(d1 - d0) <= SAME_SURFACE * d0) {
        return KIND_REAL;
    }
    if (d1 > 0.0 && (d0 <= 0.0 || d1 < d0 * (1.0 - SAME_SURFACE))) {
        return KIND_OBJECT;
    }
    return KIND_BACKGROUND;
}

float channel_ratio(float with_value, float without_value) {
    return (without_value > 1e-12 && is_finite(with_value)) ? clamp(with_value / without_value, 0.0, 1.0) : 1.0;
}

vec3 radiance_ratio(vec4 with_value, vec4 without_value) {
    return vec3(channel_ratio(with_value.r, without_value.r), channel_ratio(with_value.g, without_value.g),
                channel_ratio(with_value.b, without_value.b));
}

float luminance(vec3 c) {
    return dot(c, vec3(0.2126, 0.7152, 0.0722));
}

#include "camera_words.glsl"

// `srgb_tables` holds a texel a code (the twin's tables, `srgb_table_floats`): its linear value,
// and the halfway values (in sRGB) below and above it, -1 and 2 past the ends.
vec3 decode8(uvec3 c) {
    return vec3(imageLoad(srgb_tables, ivec2(c.r, 0)).x, imageLoad(srgb_tables, ivec2(c.g, 0)).x,
                imageLoad(srgb_tables, ivec2(c.b, 0)).x);
}

// Linear 0..1 (clamped; NaN is 0) to the nearest 8-bit sRGB code: how many of the halfway
// values lie at or below it (`partition_point` in the twin). The transfer function lands
// within a code of it; the halfway values on either side of that code, one texel, settle it.
uint encode8(float v) {
    v = isnan(v) ? 0.0 : clamp(v, 0.0, 1.0);
    uint code = uint(clamp(floor(srgb_encode(v) * 255.0 + 0.5), 0.0, 255.0));
    vec4 halfway = imageLoad(srgb_tables, ivec2(code, 0));
    if (halfway.y > v) {
        code -= 1u;
    } else if (halfway.z <= v) {
        code += 1u;
    }
    return code;
}

uvec3 encode8(vec3 v) {
    return uvec3(encode8(v.r), encode8(v.g), encode8(v.b));
}

// The exposure estimate's key for a pixel, or false where the pixel says nothing: lit,
// unshadowed real ground (r = 1 in every channel to 0.999), neither clipped nor near black in
// the camera, with a modelled luminance. The key is the bits of camera over modelled
// luminance, a non-negative float: its bits order as its values do.
bool exposure_candidate(uvec3 camera, vec4 with_value, vec4 without_value, out uint key) {
    vec3 r = radiance_ratio(with_value, without_value);
    if (!(min(min(r.x, r.y), r.z) > 0.999)) {
        return false;
    }
    if (!(all(lessThan(camera, uvec3(250u))) && any(greaterThan(camera, uvec3(5u))))) {
        return false;
    }
    float model = luminance(without_value.rgb);
    if (!(model > 1e-12 && is_finite(model))) {
        return false;
    }
    key = floatBitsToUint(luminance(decode8(camera)) / model);
    return true;
}

#endif
