// The bindings and constants every shadow-map lookup has (see map_main.glsl).
#ifndef DAYLIT_MAP_BINDINGS_GLSL
#define DAYLIT_MAP_BINDINGS_GLSL
layout(push_constant, std430) uniform MapLookupConstants {
    uvec4 size;  // width, height of the view
} pc;
#include "pixel.glsl"
#include "../facing.glsl"
#include "map_types.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0, std430) readonly buffer Frame { MapFrame frame; };
#include "shadowmap.glsl"
layout(binding = 1, rgba32f) uniform readonly image2D geometric_normal;
layout(binding = 2, r32f) uniform readonly image2D view_depth;
layout(binding = 3, r32f) uniform writeonly image2D visibility;
#endif
