#version 450
// Side quads of shadow volumes, from the extrusion pass's homogeneous vertices (w = 0 at
// infinity: reversed Z with an infinite far plane puts them at depth exactly 0, unclipped).
layout(push_constant, std430) uniform VolumeSidesConstants {
    mat4 view_projection;
} pc;
layout(location = 0) in vec4 in_position;

void main() {
    precise vec4 clip = pc.view_projection * in_position;
    gl_Position = clip;
}
