// The sky-view LUT (`sky::lut`): texel directions (build) and bilinear lookup. Needs sky.glsl
// (its `lut` row gives the layout); the including shader defines SKY_LUT_BINDING.
#ifndef DAYLIT_SKY_LUT_GLSL
#define DAYLIT_SKY_LUT_GLSL
layout(binding = SKY_LUT_BINDING, std430) SKY_LUT_ACCESS buffer SkyLut { vec4 sky_lut[]; };

// Mirrors `lut::texel_direction`.
vec3 sky_lut_direction(uint i, uint j) {
    uint width = uint(sky.lut.x), height = uint(sky.lut.y);
    float x = float(i) / float(max(width - 1u, 1u));
    float y = float(j) / float(max(height - 1u, 1u));
    float delta_phi = 2.0 * asin(min(x, 1.0));
    float elevation = 1.57079632679490 * y * y;
    float s = sin(delta_phi), c = cos(delta_phi);
    vec2 h = vec2(sky.lut.z * c - sky.lut.w * s, sky.lut.z * s + sky.lut.w * c);
    return vec3(h * cos(elevation), sin(elevation));
}

#ifdef SKY_LUT_LOOKUP
// Mirrors `SkyLut::sample`: the sky (without the sun disc) towards a unit view.
vec3 sky_lut_radiance(vec3 view) {
    uint width = uint(sky.lut.x), height = uint(sky.lut.y);
    float len = length(view.xy);
    float cos_dphi = len > 0.0 ? clamp(dot(view.xy, sky.lut.zw) / len, -1.0, 1.0) : 1.0;
    float x = sqrt(max(0.5 - 0.5 * cos_dphi, 0.0));
    float elevation = asin(clamp(view.z, 0.0, 1.0));
    float y = sqrt(clamp(elevation / 1.57079632679490, 0.0, 1.0));
    float u = x * float(width - 1u), v = y * float(height - 1u);
    uint i = min(uint(floor(u)), width - 2u), j = min(uint(floor(v)), height - 2u);
    float fu = u - float(i), fv = v - float(j);
    vec3 bottom = sky_lut[j * width + i].rgb * (1.0 - fu) + sky_lut[j * width + i + 1u].rgb * fu;
    vec3 top = sky_lut[(j + 1u) * width + i].rgb * (1.0 - fu) + sky_lut[(j + 1u) * width + i + 1u].rgb * fu;
    return bottom * (1.0 - fv) + top * fv;
}
#endif
#endif
