#version 450
// Normalised light depth (0 at the sun's side of the frustum, 1 at the far side).
layout(location = 0) out float depth;

void main() {
    depth = gl_FragCoord.z;
}
