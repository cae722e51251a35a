// Full-screen compute passes: one invocation per pixel. Each pass declares its own push-constant
// block named `pc` whose last member is `uvec4 size` (width, height in pixels).
#ifndef DAYLIT_PIXEL_GLSL
#define DAYLIT_PIXEL_GLSL
#define PIXEL_OR_RETURN(p) ivec2 p = ivec2(gl_GlobalInvocationID.xy); \
    if (p.x >= int(pc.size.x) || p.y >= int(pc.size.y)) return;
#endif
