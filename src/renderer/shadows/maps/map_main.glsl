// Every pixel's shadow-map lookup (`map_pixel.glsl`) into the visibility image. Include after
// declaring `technique` and the images map_pixel.glsl reads.
#ifndef DAYLIT_MAP_MAIN_GLSL
#define DAYLIT_MAP_MAIN_GLSL
#include "map_pixel.glsl"

void main() {
    PIXEL_OR_RETURN(p)
    imageStore(visibility, p, vec4(map_visibility(p)));
}

#endif
