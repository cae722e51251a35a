// The triangle-facing predicate of shadow volumes; include after declaring `positions`
// (vec4[], the welded caster vertices).
#ifndef DAYLIT_VOLUME_FACING_GLSL
#define DAYLIT_VOLUME_FACING_GLSL

// +1 if triangle (x, y, z) faces the sun, -1 if away, 0 in its plane. The canonical vertex
// order (smallest index first, the rest ascending) makes every edge that shares the triangle
// evaluate the very same operations; mirrors `shadows::volumes::twin::silhouette::triangle_facing`.
int triangle_facing(uint x, uint y, uint z, vec3 l) {
    uint i, j, k;
    if (x < y && x < z) { i = x; j = y; k = z; }
    else if (y < z) { i = y; j = z; k = x; }
    else { i = z; j = x; k = y; }
    int parity = j < k ? 1 : -1;
    uint q1 = j < k ? j : k;
    uint q2 = j < k ? k : j;
    vec3 p0 = positions[i].xyz, p1 = positions[q1].xyz, p2 = positions[q2].xyz;
    precise float e1x = p1.x - p0.x, e1y = p1.y - p0.y, e1z = p1.z - p0.z;
    precise float e2x = p2.x - p0.x, e2y = p2.y - p0.y, e2z = p2.z - p0.z;
    precise float cx = e1y * e2z - e1z * e2y;
    precise float cy = e1z * e2x - e1x * e2z;
    precise float cz = e1x * e2y - e1y * e2x;
    precise float d = cx * l.x + cy * l.y + cz * l.z;
    int s = d > 0.0 ? 1 : (d < 0.0 ? -1 : 0);
    return s * parity;
}

#endif
