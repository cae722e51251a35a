// The shading model; mirrors src/shading.rs line for line. Keep the two in step.
#ifndef DAYLIT_SHADING_GLSL
#define DAYLIT_SHADING_GLSL

vec3 ambient_term(vec3 albedo, vec3 ambient) {
    return albedo * ambient;
}

vec3 sun_term(vec3 albedo, vec3 normal, vec3 to_sun, vec3 sun_colour, float visibility) {
    return albedo * sun_colour * (max(dot(normal, to_sun), 0.0) * visibility);
}

float aces_fitted(float x) {
    const float a = 2.51, b = 0.03, c = 2.43, d = 0.59, e = 0.14;
    return clamp((x * (a * x + b)) / (x * (c * x + d) + e), 0.0, 1.0);
}

float srgb_encode(float linear) {
    return linear <= 0.0031308 ? 12.92 * linear : 1.055 * pow(linear, 1.0 / 2.4) - 0.055;
}

// HDR radiance to sRGB in 0..1 (the caller stores it into an 8-bit UNORM image, which rounds to
// nearest as the CPU's floor(x * 255 + 0.5) does). NaN or negative input maps to black.
float tonemap_channel(float v, float scale) {
    bool finite = !(isnan(v) || isinf(v));
    v = finite ? max(v * scale, 0.0) : 0.0;
    return srgb_encode(aces_fitted(v));
}

#endif
