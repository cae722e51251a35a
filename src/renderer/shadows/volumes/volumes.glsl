// Shared by the shadow-volume passes; the CPU twins are in src/renderer/shadows/volumes/twin/.
#ifndef DAYLIT_VOLUMES_GLSL
#define DAYLIT_VOLUMES_GLSL

#define NO_TRIANGLE 0xFFFFFFFFu
#define REVERSED 0x80000000u

// Caster modes and reasons, as `shadows::volumes::twin::casters::{CasterMode, Reason}` number them.
#define MODE_CULLED 0u
#define MODE_DEPTH_PASS 1u
#define MODE_DEPTH_FAIL 2u

// The frame's counters (`renderer::shadows::volumes::Counter` mirrors this list).
#define COUNT_SILHOUETTES 0
#define COUNT_EDGES_TESTED 1
#define COUNT_DEPTH_PASS_QUADS 2
#define COUNT_DEPTH_FAIL_QUADS 3
#define COUNT_NEAR_CAPS 4
#define COUNT_DARK_CAPS_PASS 5
#define COUNT_DARK_CAPS_FAIL 6
#define COUNT_CULLED 7
#define COUNT_CASTERS_PASS 8
#define COUNT_CASTERS_FAIL 9
#define COUNT_OVERFLOW 10
#define COUNTERS 16

// Per-frame parameters, uploaded by the host (`VolumeFrameParams`).
struct VolumeFrame {
    vec4 to_sun;          // xyz: unit vector towards the sun
    vec4 planes[5];       // view frustum: n.xyz, d; inside where dot(n, x) + d >= 0
    vec4 receivers_lo;    // box of the receivers in view
    vec4 receivers_hi;
    vec4 near_lo;         // box of the camera's near-plane rectangle
    vec4 near_hi;
    vec4 view_lo;         // box of the receivers and the near rectangle (depth-pass segments)
    vec4 view_hi;
    uvec4 sizes;          // casters, edge records, triangles; flags: bit 0 clamped, bits 1-2 forced mode
    uvec4 capacity;       // quads, cap triangles per list
};

struct Caster {
    vec4 lo;              // bounding box of the welded vertices
    vec4 hi;
    uvec4 info;           // closed (1/0), first edge record, edge records, triangles
};

struct CasterState {
    uint mode;
    float clamp;          // extrusion length along -L (m), or +inf when unclamped
    uint reason;
    uint dark_caps;       // 1 if the clamped volume needs its dark cap
};


// A triangle's weight in its caster's volume; mirrors `shadows::volumes::twin::silhouette::weight`: an open
// caster sums every prism (edge-on: 0), a closed one its light-facing prisms only (edge-on
// counts as facing away, so every edge carries 0 or +-2 and halves exactly).
int facing_weight(int f, bool closed) {
    return closed ? (f > 0 ? 1 : -1) : f;
}

#endif
