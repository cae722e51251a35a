#version 450
// The overlay's quads (`crate::overlay::OverlayQuad`), one instance each, two triangles a quad,
// placed on whole pixels of the target.
layout(push_constant, std430) uniform OverlayConstants {
    uvec4 size;  // xy: the target's pixels; z: the atlas's width in texels
} pc;
struct Quad {
    ivec4 rect;   // x0, y0, x1, y1 (exclusive), target pixels
    uvec4 atlas;  // xy: the atlas texel at (x0, y0); z: 1 for a glyph, 0 for the box
};
layout(binding = 0, std430) readonly buffer Quads { Quad quads[]; };
layout(location = 0) flat out ivec4 origin;  // xy: the quad's top-left pixel; zw: its atlas texel
layout(location = 1) flat out uint glyph;

void main() {
    // Fields read one by one: the reflection reads no copy of a whole struct.
    ivec4 rect = quads[gl_InstanceIndex].rect;
    uvec4 atlas = quads[gl_InstanceIndex].atlas;
    // Corners 0 1 2, 2 1 3 of (x0, y0), (x1, y0), (x0, y1), (x1, y1).
    int i = gl_VertexIndex;
    int c = i < 3 ? i : (i == 5 ? 3 : 5 - i);
    vec2 pixel = vec2((c & 1) == 0 ? rect.x : rect.z, (c & 2) == 0 ? rect.y : rect.w);
    gl_Position = vec4(pixel / vec2(pc.size.xy) * 2.0 - 1.0, 0.0, 1.0);
    origin = ivec4(rect.xy, ivec2(atlas.xy));
    glyph = atlas.z;
}
