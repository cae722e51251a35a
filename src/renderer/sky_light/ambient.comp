#version 450
#extension GL_GOOGLE_include_directive : require
// variant bounce: BOUNCE
// Sky light through occlusion (and, with BOUNCE, radiosity's bounce): each pixel
// interpolates its triangle's element cell, Lambertian.
layout(push_constant, std430) uniform AmbientElementsConstants {
    uvec4 size;  // width, height; z: elements per side
} pc;
#include "pixel.glsl"
#include "shading.glsl"
#include "sky_triangle.glsl"
#include "sky_cell.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0, rgba32ui) uniform readonly uimage2D surface;
layout(binding = 1, rgba32f) uniform readonly image2D albedo;
layout(binding = 2, rgba32f) uniform image2D hdr;
layout(binding = 3, std430) readonly buffer Triangles { SkyTriangle triangles[]; };
layout(binding = 4, std430) readonly buffer Irradiance { vec4 irradiance[]; };
#ifdef BOUNCE
// The bounce radiance arriving at each element side.
layout(binding = 5, std430) readonly buffer Bounce { vec4 bounce[]; };
// The bounce light the pixel reflects (albedo times the arriving bounce): the `indirect` AOV.
layout(binding = 6, rgba32f) uniform writeonly image2D indirect;
#endif

void main() {
    PIXEL_OR_RETURN(p)
    uvec4 s = imageLoad(surface, p);
#ifdef BOUNCE
    imageStore(indirect, p, vec4(0.0));
#endif
    if (s.x == 0u) return;  // background
    uint t = s.x - 1u;
    uvec3 e;
    vec3 w;
    sky_cell(uintBitsToFloat(s.y), uintBitsToFloat(s.z), triangles[t].grid.y, triangles[t].grid.x,
             triangles[t].corners.xyz, s.w != 0u ? pc.size.z : 0u, e, w);
    vec3 sky = irradiance[e.x].rgb * w.x + irradiance[e.y].rgb * w.y + irradiance[e.z].rgb * w.z;
    vec3 light = sky / 3.14159265358979;
    vec4 a = imageLoad(albedo, p);
#ifdef BOUNCE
    vec3 g = bounce[e.x].rgb * w.x + bounce[e.y].rgb * w.y + bounce[e.z].rgb * w.z;
    light += g;
    imageStore(indirect, p, vec4(a.rgb * g, 0.0));
#endif
    vec4 c = imageLoad(hdr, p);
    imageStore(hdr, p, vec4(c.rgb + ambient_term(a.rgb, light), 1.0));
}
