// HSM's cells: the cascades' depth maps in blocks of HSM_CELL x HSM_CELL texels, each holding,
// per layer, the mean and variance of that layer's warp of its texels' depths (`cells.comp`).
// The lookup (`lookup.comp`) tests the cells under PCF's kernel instead of running it: where
// the bound those two moments give proves that no texel under the kernel lies in front of the
// receiver (or none behind it), PCF would count every tap lit (or none), and the lookup says so
// exactly. Needs `frame` declared (map_types.glsl). Mirrors `shadows::maps::hsm::twin`.
#ifndef DAYLIT_HSM_CELLS_GLSL
#define DAYLIT_HSM_CELLS_GLSL

#define HSM_CELL 4
#define HSM_CELL_TEXELS 16.0
// The most cells a side a lookup tests; a wider kernel is PCF's alone.
#define HSM_MAX_CELLS 4

// What rounding can move the moments by, so that the bound stays a proof (`twin::Slack`): the
// mean of 16 warps summed in f32 (15 roundings of values up to 1, and the warps themselves
// computed in two shaders), the variance relative to itself, and the smallest variance a store
// keeps. Half floats round both moments to 11 significant bits when stored.
#ifdef HSM_CELLS_FP16
const float HSM_MEAN_SLACK = 6e-4;
const float HSM_VARIANCE_SLACK = 2e-3;
const float HSM_VARIANCE_FLOOR = 1e-7;
#else
const float HSM_MEAN_SLACK = 4e-6;
const float HSM_VARIANCE_SLACK = 1e-5;
const float HSM_VARIANCE_FLOOR = 1e-30;
#endif

int hsm_cells_side(uint c) {
    return (int(frame.cascades[c].tile.z) + HSM_CELL - 1) / HSM_CELL;
}

// A cell's place in the atlas of cells: cascades side by side, as in the depth atlas.
ivec2 hsm_cell_texel(uint c, ivec2 cell) {
    return ivec2(int(c) * hsm_cells_side(c) + cell.x, cell.y);
}

// The marks buffer: counts (`hsm::Counts`), then the marks (a bit a cell).
#define HSM_MARKS_HEADER 8u
#define HSM_COUNT_CELLS 0u
#define HSM_COUNT_LOOKUPS 1u
#define HSM_COUNT_EDGES 2u
#define HSM_COUNT_SETTLED_LIT 3u
#define HSM_COUNT_BAND 4u

// An entry of the lookup list: the pixel (x | y << 15 | cascade << 30), its map position and
// the depths PCF's taps would compare at.
struct HsmLookup {
    uint pixel;
    float u, v, near, far;
};

uint hsm_pack_pixel(ivec2 p, uint c) {
    return uint(p.x) | (uint(p.y) << 15u) | (c << 30u);
}

ivec2 hsm_pixel(uint packed) {
    return ivec2(int(packed & 0x7fffu), int((packed >> 15u) & 0x7fffu));
}

uint hsm_mark_word(uint index) {
    return HSM_MARKS_HEADER + (index >> 5u);
}

// A cell's bit in the marks and its entry in the list: row-major over the atlas of cells.
uint hsm_cell_index(uint c, ivec2 cell) {
    int side = hsm_cells_side(c);
    ivec2 t = hsm_cell_texel(c, cell);
    return uint(t.y * side * int(max(frame.counts.x, 1u)) + t.x);
}

// The cells holding every depth texel PCF's kernel (radius frame.filtering.x texels) reads
// around map position uv of cascade c, first..last inclusive. False where no cells can stand
// for the kernel: a tap would leave the map (PCF counts it lit whatever the depths), or the
// kernel needs more than HSM_MAX_CELLS cells a side.
bool hsm_block(uint c, vec2 uv, out ivec2 first, out ivec2 last) {
    float size = frame.cascades[c].tile.z;
    // Taps lie within the radius on each axis (a Poisson disc of unit radius turned, or a grid
    // of that half-width); a thousandth of a texel more for rounding.
    float reach = frame.filtering.x * (1.0 + 1e-5) + 1e-3;
    first = ivec2(0);
    last = ivec2(-1);
    if (any(lessThan(uv - reach / size, vec2(0.0))) || any(greaterThan(uv + reach / size, vec2(1.0)))) return false;
    // pcf_bilinear reads texels floor(t) and floor(t) + 1 at t = uv * size - 0.5, clamped to the tile.
    ivec2 top = ivec2(int(size) - 1);
    ivec2 lo = clamp(ivec2(floor(uv * size - 0.5 - reach)), ivec2(0), top);
    ivec2 hi = clamp(ivec2(floor(uv * size - 0.5 + reach)) + 1, ivec2(0), top);
    first = lo / HSM_CELL;
    last = hi / HSM_CELL;
    return all(lessThanEqual(last - first, ivec2(HSM_MAX_CELLS - 1)));
}

// The nearest and farthest depths PCF's taps compare at (`hsm_depth_range`): the taps' depths
// move along the receiver plane, at most this far, plus rounding.
vec2 hsm_depth_range(uint c, vec3 q, float bias, vec2 grad) {
    float spread = (abs(grad.x) + abs(grad.y)) * frame.filtering.x * frame.cascades[c].tile.w;
    float reach = spread * (1.0 + 1e-5) + 1e-6;
    float z = q.z - bias;
    return vec2(z - reach, z + reach);
}

// Whether no texel of a cell warps to w or below, from its warps' mean and variance (mv):
// Cantelli's inequality bounds the share at or below w by v / (v + (m - w)^2), and a share
// below one texel's is no texel.
bool hsm_none_at_or_below(vec2 mv, float w) {
    float d = mv.x - w - HSM_MEAN_SLACK;
    float v = mv.y * (1.0 + HSM_VARIANCE_SLACK) + HSM_VARIANCE_FLOOR;
    return d > 0.0 && (HSM_CELL_TEXELS - 1.0) * v < d * d;
}

// Whether no texel of a cell warps to w or above (the other tail).
bool hsm_none_at_or_above(vec2 mv, float w) {
    float d = w - mv.x - HSM_MEAN_SLACK;
    float v = mv.y * (1.0 + HSM_VARIANCE_SLACK) + HSM_VARIANCE_FLOOR;
    return d > 0.0 && (HSM_CELL_TEXELS - 1.0) * v < d * d;
}

#endif
