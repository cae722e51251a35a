// Materials and texture sampling; the CPU twin is src/scene/material/sampling.rs, which reads
// the same tables the same way (keep the two in step). The includer defines MATERIAL_BINDING:
// the materials, levels and texels take that binding and the two after it.

struct Material {
    uint first_level;   // the base colour texture's level 0 in the level table
    uint level_count;   // 0: no texture
    uint flags;         // wrap S 0-1, wrap T 2-3, mag linear 4, min linear 5, mip 6-7, alpha tested 8
    float alpha_cutoff;
    vec4 emissive;      // rgb: emitted radiance before the emissive texture
    uint emissive_first_level;
    uint emissive_level_count;
    uint pad0;
    uint pad1;
};
struct TextureLevel {
    uint offset;        // first texel in the texel table
    uint width;
    uint height;
    uint pad;
};

layout(binding = MATERIAL_BINDING, std430) readonly buffer MaterialTable { Material material_table[]; };
layout(binding = MATERIAL_BINDING + 1, std430) readonly buffer TextureLevels { TextureLevel texture_levels[]; };
layout(binding = MATERIAL_BINDING + 2, std430) readonly buffer Texels { uint texels[]; };

const uint MATERIAL_MAG_LINEAR = 16u;
const uint MATERIAL_MIN_LINEAR = 32u;
const uint MATERIAL_ALPHA_TESTED = 256u;
const float MIN_FOOTPRINT_COS = 1.0 / 4096.0;

// The texel table starts with the sRGB decode table: 256 floats' bits, one per code (a load is
// far cheaper than pow() per channel, and these are the twin's numbers exactly).
float srgb_to_linear(uint code) {
    return uintBitsToFloat(texels[code]);
}

vec4 decode_texel(uint t) {
    return vec4(srgb_to_linear(t & 255u), srgb_to_linear((t >> 8) & 255u), srgb_to_linear((t >> 16) & 255u),
                float(t >> 24) / 255.0);
}

int floor_clamped(float x) {
    if (isnan(x)) return 0;
    return int(clamp(floor(x), -1073741824.0, 1073741824.0));
}

// Integer division is scalar on a CPU rasteriser: the period is taken in float, exact for the
// coordinates floor_clamped gives (|i| < 2^30 against sides <= 8192 rounds the same way for all
// but coordinates no texture lookup produces).
int wrap_texel(int i, int size, uint mode) {
    if (mode == 1u) return clamp(i, 0, size - 1);
    int period = mode == 2u ? 2 * size : size;
    int t = i - period * int(floor(float(i) / float(period)));
    t = clamp(t, 0, period - 1);
    if (mode == 2u && t >= size) t = 2 * size - 1 - t;
    return t;
}

// `level` indexes the level table. Its fields are read once, one by one: a whole-struct copy
// out of a buffer is an instruction the pipeline reflection does not take.
vec4 sample_level(uint level, uint flags, vec2 uv, bool linear_filter) {
    uint offset = texture_levels[level].offset;
    int width = int(texture_levels[level].width), height = int(texture_levels[level].height);
    uint ws = flags & 3u, wt = (flags >> 2) & 3u;
    float u = uv.x * float(width), v = uv.y * float(height);
    if (!linear_filter) {
        int x = wrap_texel(floor_clamped(u), width, ws), y = wrap_texel(floor_clamped(v), height, wt);
        return decode_texel(texels[offset + uint(y * width + x)]);
    }
    u -= 0.5;
    v -= 0.5;
    int x0 = floor_clamped(u), y0 = floor_clamped(v);
    float fx = u - floor(u), fy = v - floor(v);
    int xa = wrap_texel(x0, width, ws), xb = wrap_texel(x0 + 1, width, ws);
    uint ra = offset + uint(wrap_texel(y0, height, wt) * width), rb = offset + uint(wrap_texel(y0 + 1, height, wt) * width);
    vec4 a = decode_texel(texels[ra + uint(xa)]), b = decode_texel(texels[ra + uint(xb)]);
    vec4 c = decode_texel(texels[rb + uint(xa)]), d = decode_texel(texels[rb + uint(xb)]);
    vec4 top = a + (b - a) * fx;
    vec4 bottom = c + (d - c) * fx;
    return top + (bottom - top) * fy;
}

// A texture at uv (linear RGB, alpha), white where there is none (count 0). uv_lod is the level
// of detail in texture-coordinate units (footprint_lod); the texture adds its own size.
vec4 sample_texture(uint first, uint count, uint flags, vec2 uv, float uv_lod) {
    if (count == 0u) return vec4(1.0);
    float lod = uv_lod + 0.5 * log2(float(texture_levels[first].width) * float(texture_levels[first].height));
    uint mip = (flags >> 6) & 3u;
    if (!(lod > 0.0) || mip == 0u) {
        bool linear_filter = lod > 0.0 ? (flags & MATERIAL_MIN_LINEAR) != 0u : (flags & MATERIAL_MAG_LINEAR) != 0u;
        return sample_level(first, flags, uv, linear_filter);
    }
    bool linear_filter = (flags & MATERIAL_MIN_LINEAR) != 0u;
    float top = float(count - 1u);
    lod = min(lod, top);
    if (mip == 1u) return sample_level(first + uint(min(floor(lod + 0.5), top)), flags, uv, linear_filter);
    float lo = floor(lod);
    float f = lod - lo;
    vec4 a = sample_level(first + uint(lo), flags, uv, linear_filter);
    if (f == 0.0) return a;
    vec4 b = sample_level(first + min(uint(lo) + 1u, count - 1u), flags, uv, linear_filter);
    return a + (b - a) * f;
}

// The material's base colour texture at uv.
vec4 sample_material(uint material, vec2 uv, float uv_lod) {
    return sample_texture(material_table[material].first_level, material_table[material].level_count,
                          material_table[material].flags, uv, uv_lod);
}

// The material's emitted radiance at uv: its factor times its emissive texture.
vec3 material_emission(uint material, vec2 uv, float uv_lod) {
    vec3 factor = material_table[material].emissive.rgb;
    if (!any(greaterThan(factor, vec3(0.0)))) return vec3(0.0);
    return factor * sample_texture(material_table[material].emissive_first_level,
                                   material_table[material].emissive_level_count, material_table[material].flags,
                                   uv, uv_lod).rgb;
}

// Whether the surface is there at this alpha (always, unless the material tests alpha).
bool material_covers(uint material, float alpha) {
    return (material_table[material].flags & MATERIAL_ALPHA_TESTED) == 0u || alpha >= material_table[material].alpha_cutoff;
}

// log2 of the texture coordinates under one pixel's footprint (sampling.rs `footprint_lod`).
float footprint_lod(float density_log2, float distance, float pixel_angle, float cos_view) {
    float stretch = max(abs(cos_view), MIN_FOOTPRINT_COS);
    return density_log2 + log2(distance * pixel_angle) - 0.5 * log2(stretch);
}
