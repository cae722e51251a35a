// Push constants of the G-buffer pass; mirrors `GbufferConstants` in src/renderer/gbuffer/mod.rs.
layout(push_constant, std430) uniform GbufferConstants {
    mat4 view_projection;
    vec4 camera_position;  // xyz
    vec4 camera_forward;   // xyz, unit
    float pixel_angle;     // one pixel's angular size, radians: the textures' footprint
} pc;
