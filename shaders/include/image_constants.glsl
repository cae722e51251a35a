// Push constants shared by the full-screen compute passes; mirrors `ImageConstants` in
// src/renderer/passes.rs. `size.xy` is the image size in pixels.
layout(push_constant, std430) uniform ImageConstants {
    vec4 a;
    vec4 b;
    uvec4 size;
} pc;

#define PIXEL_OR_RETURN(p) ivec2 p = ivec2(gl_GlobalInvocationID.xy); \
    if (p.x >= int(pc.size.x) || p.y >= int(pc.size.y)) return;
