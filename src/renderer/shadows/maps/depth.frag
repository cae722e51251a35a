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
    // Derivatives of the interpolated coordinates only, taken first: a value loaded from a
    // buffer is not guaranteed in the quad's helper invocations (llvmpipe gives 0 there), and
    // a derivative through it would explode along every triangle edge.
    // In texture-coordinate units: the texture adds its size as it samples.
    vec2 du = dFdx(uv), dv = dFdy(uv);
    float uv_lod = 0.5 * log2(max(dot(du, du), dot(dv, dv)));
    if (!material_covers(material, alpha * sample_material(material, uv, uv_lod).a)) discard;
#endif
    depth = gl_FragCoord.z;
}
