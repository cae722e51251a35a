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
#endif
