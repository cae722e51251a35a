// The sky light's elements (`sky_light::twin::elements::SkyElement`) and their materials.
#ifndef DAYLIT_SKY_ELEMENTS_GLSL
#define DAYLIT_SKY_ELEMENTS_GLSL
struct SkyElement {
    vec4 position;  // w: the ray origin's offset along the normal
    vec4 normal;
};
layout(binding = ELEMENTS_BINDING, std430) readonly buffer Elements { SkyElement elements[]; };

// Element side k (the back sides follow the `count` front ones): ray origin and normal.
void element_side(uint k, uint count, out vec3 origin, out vec3 n) {
    uint side = k >= count ? 1u : 0u;
    uint index = k - side * count;
    n = elements[index].normal.xyz * (side == 0u ? 1.0 : -1.0);
    vec4 position = elements[index].position;
    origin = position.xyz + n * position.w;
}
// Element side k's geometric normal (`sky_light::twin::elements::face_normal`): a ray at or
// below it goes into the surface and brings nothing.
vec3 element_face(uint k, uint count) {
    uint side = k >= count ? 1u : 0u;
    vec2 h = unpackSnorm2x16(floatBitsToUint(elements[k - side * count].normal.w));
    vec3 f = vec3(h, 1.0 - abs(h.x) - abs(h.y));
    float t = max(-f.z, 0.0);
    f.x = f.x >= 0.0 ? f.x - t : f.x + t;
    f.y = f.y >= 0.0 ? f.y - t : f.y + t;
    return normalize(f) * (side == 0u ? 1.0 : -1.0);
}
#endif
