// Materials and texture sampling; the CPU twin is src/scene/material/sampling.rs, which reads
// the same tables the same way (keep the two in step). The includer defines MATERIAL_BINDING:
// the materials, levels and texels take that binding and the two after it.

struct Material {
    uint first_level;   // in the level table
    uint level_count;   // 0: no texture
    uint flags;         // wrap S 0-1, wrap T 2-3, mag linear 4, min linear 5, mip 6-7, alpha tested 8
    float alpha_cutoff;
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

float srgb_to_linear(float c) {
    return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}

vec4 decode_texel(uint t) {
    vec4 c = vec4(float(t & 255u), float((t >> 8) & 255u), float((t >> 16) & 255u), float(t >> 24)) / 255.0;
    return vec4(srgb_to_linear(c.r), srgb_to_linear(c.g), srgb_to_linear(c.b), c.a);
}

int floor_clamped(float x) {
    if (isnan(x)) return 0;
    return int(clamp(floor(x), -1073741824.0, 1073741824.0));
}

int wrap_texel(int i, int size, uint mode) {
    if (mode == 1u) return clamp(i, 0, size - 1);
    int period = mode == 2u ? 2 * size : size;
    int t = i % period;
    if (t < 0) t += period;
    if (mode == 2u && t >= size) t = 2 * size - 1 - t;
    return t;
}

// Fields are read one by one: a whole-struct copy out of a buffer is an instruction the
// pipeline reflection does not take.
vec4 fetch_texel(uint level, uint flags, int x, int y) {
    uint width = texture_levels[level].width;
    int xs = wrap_texel(x, int(width), flags & 3u);
    int ys = wrap_texel(y, int(texture_levels[level].height), (flags >> 2) & 3u);
    return decode_texel(texels[texture_levels[level].offset + uint(ys) * width + uint(xs)]);
}

// `level` indexes the level table.
vec4 sample_level(uint level, uint flags, vec2 uv, bool linear_filter) {
    float u = uv.x * float(texture_levels[level].width), v = uv.y * float(texture_levels[level].height);
    if (!linear_filter) return fetch_texel(level, flags, floor_clamped(u), floor_clamped(v));
    u -= 0.5;
    v -= 0.5;
    int x0 = floor_clamped(u), y0 = floor_clamped(v);
    float fx = u - floor(u), fy = v - floor(v);
    vec4 a = fetch_texel(level, flags, x0, y0), b = fetch_texel(level, flags, x0 + 1, y0);
    vec4 c = fetch_texel(level, flags, x0, y0 + 1), d = fetch_texel(level, flags, x0 + 1, y0 + 1);
    vec4 top = a + (b - a) * fx;
    vec4 bottom = c + (d - c) * fx;
    return top + (bottom - top) * fy;
}

// The material's texture at uv (linear RGB, alpha), white where it has none.
vec4 sample_material(uint material, vec2 uv, float lod) {
    uint count = material_table[material].level_count;
    if (count == 0u) return vec4(1.0);
    uint first = material_table[material].first_level, flags = material_table[material].flags;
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

// Whether the surface is there at this alpha (always, unless the material tests alpha).
bool material_covers(uint material, float alpha) {
    return (material_table[material].flags & MATERIAL_ALPHA_TESTED) == 0u || alpha >= material_table[material].alpha_cutoff;
}

// log2 of the texels under one pixel's footprint (sampling.rs `footprint_lod`).
float footprint_lod(float density_log2, float distance, float pixel_angle, float cos_view) {
    float stretch = max(abs(cos_view), MIN_FOOTPRINT_COS);
    return density_log2 + log2(distance * pixel_angle) - 0.5 * log2(stretch);
}
