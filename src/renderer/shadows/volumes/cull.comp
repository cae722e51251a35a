#version 450
#extension GL_GOOGLE_include_directive : require
// One invocation per caster: is its volume (bounding box swept away from the sun) needed, how
// far to extrude it, and depth-pass or depth-fail. Mirrors `shadows::volumes::twin::casters::classify`.
#include "volumes.glsl"
layout(local_size_x = 64) in;
layout(binding = 0, std430) readonly buffer Frame { VolumeFrame frame; };
layout(binding = 1, std430) readonly buffer Casters { Caster casters[]; };
layout(binding = 2, std430) writeonly buffer States { CasterState states[]; };
layout(binding = 3, std430) buffer Counters { uint counters[]; };

// The t >= 0 range over which box c moved by -t l overlaps box r; false if none.
bool sweep_overlap(vec3 c_lo, vec3 c_hi, vec3 l, vec3 r_lo, vec3 r_hi, out float t0, out float t1) {
    t0 = 0.0;
    t1 = 1.0 / 0.0;
    for (int k = 0; k < 3; ++k) {
        float lo = c_lo[k] - r_hi[k], hi = c_hi[k] - r_lo[k], lk = l[k];
        if (lk == 0.0) {
            if (lo > 0.0 || hi < 0.0) return false;
        } else {
            float a = lo / lk, b = hi / lk;
            if (lk < 0.0) { float s = a; a = b; b = s; }
            t0 = max(t0, a);
            t1 = min(t1, b);
        }
    }
    return t0 <= t1;
}

void main() {
    uint c = gl_GlobalInvocationID.x;
    if (c >= frame.sizes.x) return;
    vec3 lo = casters[c].lo.xyz, hi = casters[c].hi.xyz, l = frame.to_sun.xyz;
    // Fields are written one by one: naga's SPIR-V reader (used for reflection) does not take
    // the OpCopyLogical a whole-struct store compiles to.
    states[c].dark_caps = 0u;
    float t0, t1;
    if (!sweep_overlap(lo, hi, l, frame.receivers_lo.xyz, frame.receivers_hi.xyz, t0, t1)) {
        states[c].mode = MODE_CULLED;
        states[c].clamp = 0.0;
        states[c].reason = 2u;
        atomicAdd(counters[COUNT_CULLED], 1u);
        return;
    }
    vec3 extent_box = hi - lo, extent_r = frame.receivers_hi.xyz - frame.receivers_lo.xyz;
    float extent = max(max(extent_box.x, extent_box.y), extent_box.z) + max(max(extent_r.x, extent_r.y), extent_r.z);
    float clamp_d = (frame.sizes.w & 1u) != 0u ? t1 + 1e-3 * extent + 1e-3 : 1.0 / 0.0;
    for (int i = 0; i < 5; ++i) {
        vec3 n = frame.planes[i].xyz;
        vec3 corner = vec3(n.x >= 0.0 ? hi.x : lo.x, n.y >= 0.0 ? hi.y : lo.y, n.z >= 0.0 ? hi.z : lo.z);
        float best = dot(n, corner) + frame.planes[i].w;
        float gain = -dot(n, l);
        float reach = gain > 0.0 ? best + gain * clamp_d : best;
        if (reach < 0.0) {
            states[c].mode = MODE_CULLED;
            states[c].clamp = 0.0;
            states[c].reason = 1u;
            atomicAdd(counters[COUNT_CULLED], 1u);
            return;
        }
    }
    states[c].clamp = clamp_d;
    bool near_inside = sweep_overlap(lo, hi, l, frame.near_lo.xyz, frame.near_hi.xyz, t0, t1) && t0 <= clamp_d;
    uint forced = (frame.sizes.w >> 1) & 3u;
    uint mode = forced != 0u ? forced : (near_inside ? MODE_DEPTH_FAIL : MODE_DEPTH_PASS);
    states[c].mode = mode;
    states[c].reason = forced != 0u ? 5u : (near_inside ? 4u : 3u);
    atomicAdd(counters[mode == MODE_DEPTH_PASS ? COUNT_CASTERS_PASS : COUNT_CASTERS_FAIL], 1u);
    // Dark caps: depth-fail always; depth-pass only if the cap (the box moved by -L clamp) can
    // meet an eye-to-surface segment. Mirrors `shadows::volumes::twin::casters::classify`.
    vec3 cap_lo = lo - l * clamp_d, cap_hi = hi - l * clamp_d;
    bool cap_seen = all(lessThanEqual(cap_lo, frame.view_hi.xyz)) && all(greaterThanEqual(cap_hi, frame.view_lo.xyz));
    states[c].dark_caps = (!isinf(clamp_d) && (mode == MODE_DEPTH_FAIL || cap_seen)) ? 1u : 0u;
}
