// The three elements of a triangle's grid cell holding barycentrics (u, v), and their
// weights; mirrors `sky_light::twin::elements::cell`.
#ifndef DAYLIT_SKY_CELL_GLSL
#define DAYLIT_SKY_CELL_GLSL

uint element_of(uint i, uint j, uint n, uint offset, uvec3 corners) {
    if (i == 0u && j == 0u) return corners.x;
    if (i == n && j == 0u) return corners.y;
    if (i == 0u && j == n) return corners.z;
    uint linear = j * (n + 1u) - (j * (j > 0u ? j - 1u : 0u)) / 2u + i;
    return offset + linear - 1u - (linear > n ? 1u : 0u);
}

// `base`: added to each element (the back sides start at the element count).
void sky_cell(float u, float v, uint steps, uint offset, uvec3 corners, uint base, out uvec3 e, out vec3 w) {
    float n = float(steps);
    float sx = clamp(u, 0.0, 1.0) * n;
    float sy = clamp(v, 0.0, 1.0) * n;
    float fi = clamp(floor(sx), 0.0, n - 1.0);
    float fj = clamp(floor(sy), 0.0, n - 1.0 - fi);
    float fs = sx - fi, fr = sy - fj;
    uint i = uint(fi), j = uint(fj);
    if (fs + fr <= 1.0) {
        e = uvec3(element_of(i, j, steps, offset, corners), element_of(i + 1u, j, steps, offset, corners),
                  element_of(i, j + 1u, steps, offset, corners)) + base;
        w = vec3(1.0 - fs - fr, fs, fr);
    } else {
        e = uvec3(element_of(i + 1u, j + 1u, steps, offset, corners), element_of(i, j + 1u, steps, offset, corners),
                  element_of(i + 1u, j, steps, offset, corners)) + base;
        w = vec3(fs + fr - 1.0, 1.0 - fs, 1.0 - fr);
    }
}

#endif
