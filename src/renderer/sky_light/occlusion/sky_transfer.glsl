// Sky occlusion's ray set and SH basis; mirrors src/renderer/sky_light/occlusion/twin.rs line for line (f32).
#ifndef DAYLIT_SKY_TRANSFER_GLSL
#define DAYLIT_SKY_TRANSFER_GLSL

const float SKY_PI = 3.14159265358979;
const float GOLDEN = 0.618034;

#include "sh_basis.glsl"

// Â_l of the clamped cosine for coefficient k.
float cosine_lobe(uint k) {
    return k == 0u ? SKY_PI : (k < 4u ? 2.0 * SKY_PI / 3.0 : SKY_PI / 4.0);
}

uint pcg_hash(uint x) {
    x = x * 747796405u + 2891336453u;
    uint word = ((x >> ((x >> 28u) + 4u)) ^ x) * 277803737u;
    return (word >> 22u) ^ word;
}

void tangents(vec3 n, out vec3 t, out vec3 b) {
    vec3 helper = abs(n.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
    t = normalize(cross(n, helper));
    b = cross(n, t);
}

vec3 sky_ray_direction(vec3 n, uint element, uint j, uint rays) {
    float u1 = (float(j) + 0.5) / float(rays);
    float offset = float(pcg_hash(element)) * (1.0 / 4294967296.0);
    float u2 = fract(float(j) * GOLDEN + offset);
    float r = sqrt(u1);
    float phi = 2.0 * SKY_PI * u2;
    vec3 t, b;
    tangents(n, t, b);
    return normalize(t * (r * cos(phi)) + b * (r * sin(phi)) + n * sqrt(max(1.0 - u1, 0.0)));
}

#endif
