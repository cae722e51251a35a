#version 450
// A glyph's coverage from the atlas as the alpha of white, or the darkened box, drawn over the
// target by the pipeline's blend (`Blend::Over`). The CPU twin is `GlyphAtlas::draw`.
layout(push_constant, std430) uniform OverlayConstants {
    uvec4 size;  // xy: the target's pixels; z: the atlas's width in texels
} pc;
layout(binding = 1, std430) readonly buffer Atlas { uint words[]; };  // four coverage bytes a word
layout(location = 0) flat in ivec4 origin;
layout(location = 1) flat in uint glyph;
layout(location = 0) out vec4 colour;

// `overlay::BOX_KEEPS`: how much of what lies under the box it keeps.
const float BOX_KEEPS = 0.4;

void main() {
    if (glyph == 0u) {
        colour = vec4(0.0, 0.0, 0.0, 1.0 - BOX_KEEPS);
        return;
    }
    ivec2 texel = origin.zw + ivec2(gl_FragCoord.xy) - origin.xy;
    uint i = uint(texel.y) * pc.size.z + uint(texel.x);
    float coverage = float((words[i >> 2] >> (8u * (i & 3u))) & 0xffu) / 255.0;
    colour = vec4(1.0, 1.0, 1.0, coverage);
}
