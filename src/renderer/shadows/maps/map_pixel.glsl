// The per-pixel lookup every shadow-map technique shares: facing test, receiver position,
// cascade choice, bias, the technique's own `technique(...)`, and the blend across a cascade's
// far seam. Include after declaring `technique` and the images below; `map_main.glsl` runs it
// over every pixel. Bindings 0-3 are fixed; a technique's own maps start at binding 4.
#ifndef DAYLIT_MAP_PIXEL_GLSL
#define DAYLIT_MAP_PIXEL_GLSL

// Pixel p's visibility; -1 where `technique` answered -1 (undecided: HSM's classification
// leaves such pixels to a later pass).
float map_visibility(ivec2 p) {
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
        if (s < 0.0) return -1.0;
        // Near a cascade's far split, fade into the next so the seam does not show.
        float next = next_cascade_weight(c, d);
        if (next > 0.0) {
            float b2;
            vec3 q2 = biased_map_position(c + 1u, world, g.xyz, b2);
            vec2 grad2 = receiver_plane_gradient(c + 1u, g.xyz);
            float s2 = in_map(q2) ? technique(c + 1u, q2, b2, grad2, p) : 1.0;
            if (s2 < 0.0) return -1.0;
            s = mix(s, s2, next);
        }
        v = s;
    }
    return v;
}

#endif
