// The shadow maps' per-frame parameters; mirrors `MapFrame` in src/renderer/shadows/maps/frame.rs.
#ifndef DAYLIT_MAP_TYPES_GLSL
#define DAYLIT_MAP_TYPES_GLSL

struct MapCascade {
    mat4 world_to_map;  // world -> (u, v, depth), each in 0..1 over the cascade's frustum
    vec4 tile;          // x0, y0 of its tile in the atlas (texels), size, 1 / size
    vec4 scale;         // texel size (m), depth range (m), split near (m), split far (m)
    vec4 grid;          // xy: the frustum's corner in texels of the light's world-fixed grid
};

struct MapFrame {
    vec4 to_sun;           // xyz towards the sun; w 1 while above the horizon
    vec4 camera_position;  // xyz
    vec4 camera_forward;
    vec4 camera_right;
    vec4 camera_up;
    vec4 intrinsics;       // fx, fy, cx, cy (pixels)
    uvec4 counts;          // cascades, layers, view width, view height
    vec4 bias;             // slope bias (texels), normal offset (texels), receiver plane (0/1), cascade blend
    vec4 filtering;         // PCF radius (texels), min variance, light bleeding, MSM bias
    vec4 evsm;             // c+, c-, tan(sun angular radius), 0
    uvec4 taps;            // PCF taps, kernel (0 Poisson, 1 grid), PCSS blocker taps, PCSS filter taps
    MapCascade cascades[4];
    vec4 poisson[64];      // xy: a Poisson disc of unit radius (the first N used)
};

#endif
