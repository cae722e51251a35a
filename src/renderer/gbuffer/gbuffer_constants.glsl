// Push constants of the G-buffer pass; mirrors `GbufferConstants` in src/renderer/gbuffer/mod.rs.
layout(push_constant, std430) uniform GbufferConstants {
    mat4 view_projection;
    vec4 camera_position;  // xyz
    vec4 camera_forward;   // xyz, unit
    float pixel_angle;     // one pixel's angular size, radians: the textures' footprint
    uint virtual_first;    // triangles [virtual_first, virtual_end) of the draw are virtual
    uint virtual_end;      // objects (AR); two uints, not a uvec2, to keep the Rust layout
} pc;
