// The per-pixel loop every shadow-map lookup shares: facing test, receiver position, cascade
// choice, bias, the technique's own `technique(...)`, and the blend across a cascade's far
// seam. Include after declaring `technique` and the images below. Bindings 0-3 are fixed;
// a technique's own maps start at binding 4.
#ifndef DAYLIT_MAP_MAIN_GLSL
#define DAYLIT_MAP_MAIN_GLSL

// Whether map position q lies across the map. A cascade is focused on where its casters' shadows
// can fall (`frusta::focus`): a receiver beside that area has no caster above it and is lit,
// whatever the technique's reading of the empty texels at the map's edge would say (MSM's
// moment bias reads an empty texel as partly occupied).
bool in_map(vec3 q) {
    return all(greaterThanEqual(q.xy, vec2(0.0))) && all(lessThanEqual(q.xy, vec2(1.0)));
}

void main() {
    PIXEL_OR_RETURN(p)
    vec4 g = imageLoad(geometric_normal, p);
    float v = facing_visibility(g, frame.to_sun);
    if (v > 0.0 && g.w > 0.5) {
        float d = imageLoad(view_depth, p).r;
        vec3 world = receiver_position(p, d);
        uint c = cascade_for(d);
        float bias;
        vec3 q = biased_map_position(c, world, g.xyz, bias);
        vec2 grad = receiver_plane_gradient(c, g.xyz);
        float s = in_map(q) ? technique(c, q, bias, grad, p) : 1.0;
        // Near a cascade's far split, fade into the next so the seam does not show.
        uint n = max(frame.counts.x, 1u);
        if (c + 1u < n) {
            float far = frame.cascades[c].scale.w, near = frame.cascades[c].scale.z;
            float band = frame.bias.w * (far - near);
            if (band > 0.0 && d > far - band) {
                float b2;
                vec3 q2 = biased_map_position(c + 1u, world, g.xyz, b2);
                vec2 grad2 = receiver_plane_gradient(c + 1u, g.xyz);
                float s2 = in_map(q2) ? technique(c + 1u, q2, b2, grad2, p) : 1.0;
                s = mix(s, s2, clamp((d - (far - band)) / band, 0.0, 1.0));
            }
        }
        v = s;
    }
    imageStore(visibility, p, vec4(v));
}

#endif
