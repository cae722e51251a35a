// The sun-facing test every shadow technique shares; mirrors `cpu::shadow::facing_visibility`.
#ifndef DAYLIT_FACING_GLSL
#define DAYLIT_FACING_GLSL

// `g`: the G-buffer's geometric normal (xyz on the camera's side, zero on the sky); `sun`:
// xyz towards the sun, w 1 while it is above the horizon (below it, no surface is lit). `precise`
// and the written-out sum keep the compiler from fusing it differently from the CPU twin.
float facing_visibility(vec4 g, vec4 sun) {
    if (g.x == 0.0 && g.y == 0.0 && g.z == 0.0) return 1.0;  // the sky
    if (sun.w == 0.0) return 0.0;
    precise float d = g.x * sun.x + g.y * sun.y + g.z * sun.z;
    return d > 0.0 ? 1.0 : 0.0;
}

#endif
