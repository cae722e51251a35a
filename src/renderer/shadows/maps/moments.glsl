// The math of filterable shadow maps; mirrors src/renderer/shadows/maps/twin/moments.rs function for function.
#ifndef DAYLIT_MOMENTS_GLSL
#define DAYLIT_MOMENTS_GLSL

float linstep(float lo, float hi, float v) {
    return clamp((v - lo) / max(hi - lo, 1e-12), 0.0, 1.0);
}

float chebyshev(float m1, float m2, float t, float min_variance, float bleed) {
    if (t <= m1) return 1.0;
    float variance = max(m2 - m1 * m1, min_variance);
    float d = t - m1;
    float p = variance / (variance + d * d);
    return linstep(bleed, 1.0, p);
}

vec2 evsm_warp(float depth, float c_pos, float c_neg) {
    float d = 2.0 * depth - 1.0;
    return vec2(exp(c_pos * d), -exp(-c_neg * d));
}

float evsm(vec4 m, float t, float c_pos, float c_neg, float min_variance, float bleed) {
    vec2 w = evsm_warp(t, c_pos, c_neg);
    float dp = c_pos * w.x, dn = c_neg * w.y;
    float p = chebyshev(m.x, m.y, w.x, min_variance * dp * dp, bleed);
    float n = chebyshev(m.z, m.w, w.y, min_variance * dn * dn, bleed);
    return min(p, n);
}

vec4 msm_moments(float d) {
    float d2 = d * d;
    return vec4(d, d2, d2 * d, d2 * d2);
}

float msm_hamburger(vec4 moments, float z, float alpha) {
    vec4 b = moments * (1.0 - alpha) + 0.5 * alpha;
    float l32_d22 = -b.x * b.y + b.z;
    float d22 = -b.x * b.x + b.y;
    float squared_depth_variance = -b.y * b.y + b.w;
    float d33_d22 = squared_depth_variance * d22 - l32_d22 * l32_d22;
    if (d22 <= 0.0 || d33_d22 <= 0.0) return z <= b.x ? 1.0 : 0.0;
    float inv_d22 = 1.0 / d22;
    float l32 = l32_d22 * inv_d22;
    vec3 c = vec3(1.0, z, z * z);
    c.y -= b.x;
    c.z -= b.y + l32 * c.y;
    c.y *= inv_d22;
    c.z *= d22 / d33_d22;
    c.y -= l32 * c.z;
    c.x -= c.y * b.x + c.z * b.y;
    float p = c.y / c.z;
    float q = c.x / c.z;
    float r = sqrt(max(p * p * 0.25 - q, 0.0));
    float z1 = -p * 0.5 - r, z2 = -p * 0.5 + r;
    vec4 s = z2 < z ? vec4(z1, z, 1.0, 1.0) : (z1 < z ? vec4(z, z1, 0.0, 1.0) : vec4(0.0));
    float quotient = (s.x * z2 - b.x * (s.x + z2) + b.y) / ((z2 - s.y) * (z - z1));
    float lit = 1.0 - clamp(s.z + s.w * quotient, 0.0, 1.0);
    if (isnan(lit) || isinf(lit)) return z <= b.x ? 1.0 : 0.0;
    return lit;
}

// Layer j's warp of a normalised depth, with the layer grown by `overlap` of its range on
// each side: 0 in front of the layer, 1 behind it, linear within.
float layer_warp(float d, float lo, float hi, float overlap) {
    float e = overlap * (hi - lo);
    return clamp((d - (lo - e)) / max((hi + e) - (lo - e), 1e-9), 0.0, 1.0);
}

#endif
