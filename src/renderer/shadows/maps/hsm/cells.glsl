// HSM's cells: the cascades' depth maps in blocks of HSM_CELL x HSM_CELL texels, each holding
// the moments of its texels' depths that a receiver plane needs (`cells.comp`): the mean, the
// variance about it, and the covariances of depth with the texel's offset from the cell's
// centre along u and v. From those, the mean and variance of the depths' heights over any
// plane follow exactly (the offsets' own moments are the grid's), so a lookup tests its own
// receiver plane, not a flat depth: a sloped ground clear of casters settles as readily as a
// flat one. Needs `frame` declared (map_types.glsl). Mirrors `shadows::maps::hsm::twin`.
#ifndef DAYLIT_HSM_CELLS_GLSL
#define DAYLIT_HSM_CELLS_GLSL

#define HSM_CELL 4
#define HSM_CELL_TEXELS 16.0
// The most cells a side a lookup tests; a wider kernel is PCF's alone.
#define HSM_MAX_CELLS 4

// What rounding can move the moments by, so that the bound stays a proof (`twin::Slack`): the
// heights' mean (16 depths up to 1 summed in f32, the plane evaluated here and PCF's taps'
// depths along it in another order), the variance relative to the terms it is summed from,
// and an absolute floor.
const float HSM_MEAN_SLACK = 4e-6;
const float HSM_VARIANCE_SLACK = 1e-5;
const float HSM_VARIANCE_FLOOR = 1e-12;
// The variance of a texel's offset from its cell's centre along one axis: offsets -1.5..1.5.
const float HSM_OFFSET_VARIANCE = 1.25;

int hsm_cells_side(uint c) {
    return (int(frame.cascades[c].tile.z) + HSM_CELL - 1) / HSM_CELL;
}

// A cell's place in the atlas of cells: cascades side by side, as in the depth atlas.
ivec2 hsm_cell_texel(uint c, ivec2 cell) {
    return ivec2(int(c) * hsm_cells_side(c) + cell.x, cell.y);
}

// The marks buffer: the counts (HSM_MARKS_HEADER words, `hsm::COUNT_WORDS`), then the marks
// (a bit a cell).
#define HSM_MARKS_HEADER 8u
#define HSM_COUNT_CELLS 0u
#define HSM_COUNT_LOOKUPS 1u
#define HSM_COUNT_EDGES 2u
#define HSM_COUNT_SETTLED_LIT 3u
#define HSM_COUNT_BAND 4u
// Work groups of `receivers.comp` and of `classify.comp` that have finished: the last of each
// writes the dispatch over the lists it completed (`hsm_list_groups`).
#define HSM_COUNT_RECEIVERS_DONE 5u
#define HSM_COUNT_CLASSIFY_DONE 6u

// The dispatch over a list of `count` entries: groups of 64, spread over y past `most_x`
// groups in x (as `compute_pass::linear_groups`).
uvec3 hsm_list_groups(uint count, uint most_x) {
    uint groups = max((count + 63u) / 64u, 1u);
    uint x = min(groups, most_x);
    return uvec3(x, (groups + x - 1u) / x, 1u);
}

// Whether this work group is the last of its dispatch to finish, counted in marks[done]
// after every invocation's writes to the marks and lists are made available (call from
// every invocation, after its last write; true in one invocation of one group).
#define HSM_LAST_GROUP(done, is_last) \
    memoryBarrierBuffer(); \
    barrier(); \
    if (gl_LocalInvocationIndex == 0u) { \
        uint groups_ = gl_NumWorkGroups.x * gl_NumWorkGroups.y * gl_NumWorkGroups.z; \
        is_last = atomicAdd(marks[done], 1u) == groups_ - 1u; \
        if (is_last) memoryBarrierBuffer(); \
    }

// An entry of the lookup list: the pixel (x | y << 15 | cascade << 30), its map position, the
// depth PCF's central tap compares at, and the receiver plane's depth gradient per unit of u
// and v (PCF's taps compare along it).
struct HsmLookup {
    uint pixel;
    float u, v, depth, grad_u, grad_v;
};

// On the edge list, where the cascade is not kept: a pixel in a cascade's blend band.
#define HSM_BAND_PIXEL (1u << 30u)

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
// kernel needs more than HSM_MAX_CELLS cells a side, or a cell overhangs the tile.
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
    // A cell overhanging the tile's edge (a size no multiple of 4) holds clamped texels.
    if (any(greaterThanEqual(last * HSM_CELL + (HSM_CELL - 1), ivec2(int(size))))) return false;
    return all(lessThanEqual(last - first, ivec2(HSM_MAX_CELLS - 1)));
}

// A cell's moments (mean, variance, covariance with u and v offsets) seen from a receiver
// plane: the mean and variance of its texels' heights above the plane, the plane's depth
// taken `at` (its depth at the cell's centre) and `grad` (its gradient per texel).
vec2 hsm_heights(vec4 m, float at, vec2 grad) {
    float mean = m.x - at;
    float cross = 2.0 * dot(grad, m.zw);
    float along = HSM_OFFSET_VARIANCE * dot(grad, grad);
    float variance = max(m.y - cross + along, 0.0);
    float slack = HSM_VARIANCE_SLACK * (m.y + abs(cross) + along) + HSM_VARIANCE_FLOOR;
    return vec2(mean, variance + slack);
}

// Whether every height (mean, variance as `hsm_heights` gives) exceeds `margin`: Cantelli's
// inequality bounds the share at or below by v / (v + (m - margin)^2), and a share below one
// texel's (1/16) is no texel.
bool hsm_all_above(vec2 h, float margin) {
    float d = h.x - margin - HSM_MEAN_SLACK;
    return d > 0.0 && (HSM_CELL_TEXELS - 1.0) * h.y < d * d;
}

// Whether every height lies below -margin (the other tail).
bool hsm_all_below(vec2 h, float margin) {
    float d = -margin - h.x - HSM_MEAN_SLACK;
    return d > 0.0 && (HSM_CELL_TEXELS - 1.0) * h.y < d * d;
}

#endif
