#version 450
#extension GL_GOOGLE_include_directive : require
// Reduces an iteration's residual and total (maxima) from the gather's work groups into the
// solve's state (`RadiosityState`): its row, the iterations run, and whether it has converged
// (max|ΔB| <= tolerance · max|B|, `radiosity::SolveSettings::converged`). After convergence
// the later iterations leave the state as it is.
layout(push_constant, std430) uniform RadiosityResidualConstants {
    uvec4 counts;     // x: work-group partials to sum, y: this iteration
    vec4 tolerance;   // x
} pc;
layout(local_size_x = 256) in;
layout(binding = 0, std430) readonly buffer Partials { vec2 partials[]; };
// Words: 0 iterations run, 1 converged, 2..4 culling counts, 5..7 unused; from word 8 one
// (residual, total) pair per iteration.
layout(binding = 1, std430) buffer State { uint state[]; };

shared vec2 sums[256];

void main() {
    if (state[1] != 0u) return;
    uint l = gl_LocalInvocationIndex;
    vec2 s = vec2(0.0);
    for (uint i = l; i < pc.counts.x; i += 256u) s = max(s, partials[i]);
    sums[l] = s;
    barrier();
    for (uint h = 128u; h > 0u; h >>= 1u) {
        if (l < h) sums[l] = max(sums[l], sums[l + h]);
        barrier();
    }
    if (l == 0u) {
        uint i = pc.counts.y;
        vec2 total = sums[0];
        state[8u + 2u * i] = floatBitsToUint(total.x);
        state[9u + 2u * i] = floatBitsToUint(total.y);
        state[0] = i + 1u;
        state[1] = total.x <= pc.tolerance.x * total.y ? 1u : 0u;
    }
}
