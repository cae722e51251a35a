// The sky-view LUT (`sky::lut`): texel directions (build) and bilinear lookup. Needs sky.glsl
// (its `lut` row gives the layout). The including shader defines SKY_LUT_BINDING for the LUT as
// a buffer (built, or filtered by hand), or SKY_LUT_TEXTURE_BINDING and SKY_LUT_SAMPLER_BINDING
// for the LUT as an image filtered by the sampler.
#ifndef DAYLIT_SKY_LUT_GLSL
#define DAYLIT_SKY_LUT_GLSL
#ifdef SKY_LUT_BINDING
layout(binding = SKY_LUT_BINDING, std430) SKY_LUT_ACCESS buffer SkyLut { vec4 sky_lut[]; };
#endif
#ifdef SKY_LUT_TEXTURE_BINDING
layout(binding = SKY_LUT_TEXTURE_BINDING) uniform texture2D sky_lut_texture;
layout(binding = SKY_LUT_SAMPLER_BINDING) uniform sampler sky_lut_sampler;
#endif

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
// Mirrors `lut::coordinates`: where a unit view falls in the LUT, in texels (texel (i, j) at
// (i, j)).
vec2 sky_lut_coordinates(vec3 view) {
    uint width = uint(sky.lut.x), height = uint(sky.lut.y);
    float len = length(view.xy);
    float cos_dphi = len > 0.0 ? clamp(dot(view.xy, sky.lut.zw) / len, -1.0, 1.0) : 1.0;
    float x = sqrt(max(0.5 - 0.5 * cos_dphi, 0.0));
    float elevation = asin(clamp(view.z, 0.0, 1.0));
    float y = sqrt(clamp(elevation / 1.57079632679490, 0.0, 1.0));
    return vec2(x * float(width - 1u), y * float(height - 1u));
}

#ifdef SKY_LUT_TEXTURE_BINDING
// Mirrors `SkyLut::sample` through the sampler's bilinear filter (clamped to the edge, as the
// twin clamps its cell): texel (i, j)'s centre is at ((i + 0.5) / width, (j + 0.5) / height).
vec3 sky_lut_radiance(vec3 view) {
    vec2 uv = (sky_lut_coordinates(view) + 0.5) / sky.lut.xy;
    return textureLod(sampler2D(sky_lut_texture, sky_lut_sampler), uv, 0.0).rgb;
}
#else
// Mirrors `SkyLut::sample`: the sky (without the sun disc) towards a unit view.
vec3 sky_lut_radiance(vec3 view) {
    uint width = uint(sky.lut.x), height = uint(sky.lut.y);
    vec2 texel = sky_lut_coordinates(view);
    float u = texel.x, v = texel.y;
    uint i = min(uint(floor(u)), width - 2u), j = min(uint(floor(v)), height - 2u);
    float fu = u - float(i), fv = v - float(j);
    vec3 bottom = sky_lut[j * width + i].rgb * (1.0 - fu) + sky_lut[j * width + i + 1u].rgb * fu;
    vec3 top = sky_lut[(j + 1u) * width + i].rgb * (1.0 - fu) + sky_lut[(j + 1u) * width + i + 1u].rgb * fu;
    return bottom * (1.0 - fv) + top * fv;
}
#endif
#endif
#endif
