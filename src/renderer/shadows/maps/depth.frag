#version 450
#extension GL_GOOGLE_include_directive : require
// variant masked: MATERIALS
// Normalised light depth (0 at the sun's side of the frustum, 1 at the far side). MATERIALS
// (a scene with alpha-tested materials) leaves out what the alpha test cuts, so masked casters
// cast their holes. The level of detail is the map texel's footprint from the rasteriser's
// derivatives: the maps have no CPU twin to agree with, and the texel is what the map resolves.
layout(location = 0) in vec2 uv;
layout(location = 1) in float alpha;
layout(location = 2) flat in uint material;
layout(location = 0) out float depth;

#ifdef MATERIALS
#define MATERIAL_BINDING 0
#include "material.glsl"
#endif

void main() {
#ifdef MATERIALS
    float lod = -1.0;
    uint count = materials[material].level_count;
    if (count > 0u) {
        uint first = materials[material].first_level;
        vec2 size = vec2(float(texture_levels[first].width), float(texture_levels[first].height));
        vec2 dx = dFdx(uv * size), dy = dFdy(uv * size);
        lod = 0.5 * log2(max(dot(dx, dx), dot(dy, dy)));
    }
    if (!material_covers(material, alpha * sample_material(material, uv, lod).a)) discard;
#endif
    depth = gl_FragCoord.z;
}
