#version 450
#extension GL_GOOGLE_include_directive : require
// Radiosity caster culling's fragment mask (`culling::receivers_fragment`): the elements of
// the cell each pixel sees, on the side it sees, through the G-buffer's `surface`.
layout(push_constant, std430) uniform CullingFragmentConstants {
    uvec4 size;  // width, height; z: elements per side
} pc;
#include "pixel.glsl"
#include "culling.glsl"
#include "sky_triangle.glsl"
#include "../../sky_cell.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0, rgba32ui) uniform readonly uimage2D surface;
layout(binding = 1, std430) readonly buffer Triangles { SkyTriangle triangles[]; };
layout(binding = 2, std430) buffer Flags { uint flags[]; };

void main() {
    PIXEL_OR_RETURN(p)
    uvec4 s = imageLoad(surface, p);
    if (s.x == 0u) return;  // background
    uint t = s.x - 1u;
    uvec3 e;
    vec3 w;
    sky_cell(uintBitsToFloat(s.y), uintBitsToFloat(s.z), triangles[t].grid.y, triangles[t].grid.x,
             triangles[t].corners.xyz, s.w != 0u ? pc.size.z : 0u, e, w);
    atomicOr(flags[e.x], RECEIVER);
    atomicOr(flags[e.y], RECEIVER);
    atomicOr(flags[e.z], RECEIVER);
}
