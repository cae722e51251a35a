#version 450
// One triangle over the whole viewport at the far plane (reversed Z: depth 0), for passes that
// run only where the G-buffer drew nothing (depth test EQUAL against its cleared depth).
void main() {
    vec2 corner = vec2(float((gl_VertexIndex << 1) & 2), float(gl_VertexIndex & 2));
    gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
}
