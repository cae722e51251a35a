// The bindings and constants every shadow-map lookup has (see map_main.glsl).
#ifndef DAYLIT_MAP_BINDINGS_GLSL
#define DAYLIT_MAP_BINDINGS_GLSL
layout(push_constant, std430) uniform MapLookupConstants {
    uvec4 size;  // width, height of the view
} pc;
#include "pixel.glsl"
#include "../facing.glsl"
#include "map_types.glsl"
#ifndef MAP_OWN_WORK_GROUP
// One invocation a pixel (a shader over a list of pixels declares its own).
layout(local_size_x = 8, local_size_y = 8) in;
#endif
// A uniform block (its layout is the same under std140: vec4s, mat4s and arrays of them): every
// invocation reads the same cascades and taps, which a CPU driver gathers per lane from storage.
layout(binding = 0, std140) uniform Frame { MapFrame frame; };
#include "shadowmap.glsl"
layout(binding = 1, rgba32f) uniform readonly image2D geometric_normal;
layout(binding = 2, r32f) uniform readonly image2D view_depth;
layout(binding = 3, r32f) uniform writeonly image2D visibility;
#endif
