// Per triangle of the scene: where its sky-light elements are (`sky_light::twin::SkyTriangle`).
#ifndef DAYLIT_SKY_TRIANGLE_GLSL
#define DAYLIT_SKY_TRIANGLE_GLSL
struct SkyTriangle {
    vec4 v0;       // xyz: the corners' positions
    vec4 v1;
    vec4 v2;
    uvec4 corners; // xyz: the corners' vertex indices (their elements); w: the object
    uvec4 grid;    // x: the triangle's first own element, y: grid steps
};
#endif
