#version 450
#extension GL_GOOGLE_include_directive : require
// variant lut: SKY_LUT_LOOKUP
// Projects the sky's radiance onto 9 spherical-harmonic coefficients per channel over the
// grid of src/sky/sh.rs (SH_ROWS x SH_COLUMNS equal-area cells). One workgroup; each
// invocation sums a strided share of the cells, then a tree reduction in shared memory, so the
// result does not depend on scheduling.
// With SKY_LUT_LOOKUP the cells sample the sky-view LUT.
#define SKY_BINDING 0
#include "sky.glsl"
#ifdef SKY_LUT_LOOKUP
#define SKY_LUT_BINDING 2
#define SKY_LUT_ACCESS readonly
#include "sky_lut.glsl"
#define SKY(v) sky_lut_radiance(v)
#else
#define SKY(v) sky_radiance(v)
#endif
#define THREADS 128
#define ROWS 64
#define COLUMNS 128
layout(local_size_x = THREADS) in;
layout(binding = 1, std430) writeonly buffer Sh { vec4 coefficients[9]; };

shared vec3 partial[THREADS][9];

#include "sh_basis.glsl"

void main() {
    uint t = gl_LocalInvocationID.x;
    vec3 sum[9];
    for (int k = 0; k < 9; ++k) sum[k] = vec3(0.0);
    const float d_omega = 4.0 * 3.14159265358979 / float(ROWS * COLUMNS);
    for (uint cell = t; cell < ROWS * COLUMNS; cell += THREADS) {
        uint row = cell / COLUMNS, column = cell % COLUMNS;
        float u = 1.0 - 2.0 * (float(row) + 0.5) / float(ROWS);
        float phi = (float(column) + 0.5) / float(COLUMNS) * 6.28318530717959;
        float s = sqrt(max(1.0 - u * u, 0.0));
        vec3 d = vec3(s * cos(phi), s * sin(phi), u);
        // Only the sky contributes; the lower hemisphere (the ground's bounce) is not projected.
        vec3 l = d.z > 0.0 ? SKY(d) : vec3(0.0);
        float y[9];
        sh_basis(d, y);
        for (int k = 0; k < 9; ++k) sum[k] += l * (y[k] * d_omega);
    }
    for (int k = 0; k < 9; ++k) partial[t][k] = sum[k];
    barrier();
    for (uint stride = THREADS / 2; stride > 0; stride /= 2) {
        if (t < stride) {
            for (int k = 0; k < 9; ++k) partial[t][k] += partial[t + stride][k];
        }
        barrier();
    }
    if (t == 0) {
        for (int k = 0; k < 9; ++k) coefficients[k] = vec4(partial[0][k], 0.0);
    }
}
