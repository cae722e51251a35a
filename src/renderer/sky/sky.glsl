// The renderer's sky, mirroring src/sky/model.rs and src/renderer/sky.rs (`SkyParams`).
// Radiance unit: linear sRGB scaled so that luminance is in kcd/m².
#ifndef DAYLIT_SKY_GLSL
#define DAYLIT_SKY_GLSL

struct SkyParams {
    vec4 header;        // x: model (0 constant, 1 Perez/Preetham, 2 Hosek), y: twilight fade, z: cos(sun radius), w: solar x origin
    vec4 sun_true;      // xyz: unit vector to the true sun, east-north-up
    vec4 sun_apparent;  // xyz: unit vector to the apparent sun; w: sin(sun radius)
    vec4 constant_rgb;  // rgb: constant model radiance; w: Hosek unit to kcd/m²
    vec4 night;         // rgb: night-sky floor
    vec4 zenith;        // Preetham: Yz, xz, yz, unused
    vec4 perez[6];      // Preetham A..E and F(0, θs) for Y ([0],[1]), x ([2],[3]), y ([4],[5]): [2k] = ABCD, [2k+1] = (E, norm, 0, 0)
    vec4 hosek[9];      // channel c: [3c] = ABCD, [3c+1] = EFGH, [3c+2] = (I, L_M, 0, 0)
    vec4 solar[18];     // Hosek solar RGB polynomial of the sun centre's segment, turbidity-mixed: float (c*4 + k)*6 + j
    vec4 lut;           // the sky-view LUT: columns, rows, the sun's horizontal direction (east, north)
};

// The including shader defines SKY_BINDING. Functions read the block directly: copying it into
// a local struct would emit OpCopyLogical, which the reflection front end rejects. A uniform
// block, not a storage buffer: every invocation reads the same parameters, and a CPU driver
// gathers storage loads per lane.
layout(binding = SKY_BINDING, std140) uniform SkyBuffer { SkyParams sky; };

float solar_coefficient(int i) {
    return sky.solar[i / 4][i % 4];
}

vec3 gamut_map_constant_luminance(vec3 rgb) {
    float y = dot(rgb, vec3(0.2126729, 0.7151522, 0.0721750));
    if (!(y > 0.0) || isinf(y)) return vec3(0.0);
    float m = min(rgb.r, min(rgb.g, rgb.b));
    if (m >= 0.0) return rgb;
    float t = clamp(m / (m - y), 0.0, 1.0);
    return max(rgb + t * (vec3(y) - rgb), vec3(0.0));
}

float perez_f(vec4 abcd, float e, float cos_theta, float gamma, float cg) {
    return (1.0 + abcd.x * exp(abcd.y / cos_theta)) * (1.0 + abcd.z * exp(abcd.w * gamma) + e * cg * cg);
}

vec3 preetham_rgb(float cos_theta, float gamma) {
    float cg = cos(gamma);  // shared by the three distributions
    float x = sky.zenith.y * perez_f(sky.perez[2], sky.perez[3].x, cos_theta, gamma, cg) / sky.perez[3].y;
    float y = sky.zenith.z * perez_f(sky.perez[4], sky.perez[5].x, cos_theta, gamma, cg) / sky.perez[5].y;
    float Y = sky.zenith.x * perez_f(sky.perez[0], sky.perez[1].x, cos_theta, gamma, cg) / sky.perez[1].y;
    vec3 xyz = vec3(x * Y / y, Y, (1.0 - x - y) * Y / y);
    vec3 rgb = vec3(
        3.2406 * xyz.x - 1.5372 * xyz.y - 0.4986 * xyz.z,
        -0.9689 * xyz.x + 1.8758 * xyz.y + 0.0415 * xyz.z,
        0.0557 * xyz.x - 0.2040 * xyz.y + 1.0570 * xyz.z);
    bool finite = !(any(isnan(rgb)) || any(isinf(rgb)) || isnan(Y) || isinf(Y));
    return finite ? rgb : vec3(0.0);
}

vec3 hosek_rgb(float cos_theta, float gamma) {
    float cg = cos(gamma);
    vec3 out_rgb;
    for (int c = 0; c < 3; ++c) {
        vec4 p0 = sky.hosek[3 * c], p1 = sky.hosek[3 * c + 1], p2 = sky.hosek[3 * c + 2];
        float A = p0.x, B = p0.y, C = p0.z, D = p0.w, E = p1.x, F = p1.y, G = p1.z, H = p1.w, I = p2.x;
        float chi = (1.0 + cg * cg) / pow(1.0 + H * H - 2.0 * H * cg, 1.5);
        out_rgb[c] = p2.y * (1.0 + A * exp(B / (cos_theta + 0.01)))
            * (C + D * exp(E * gamma) + F * cg * cg + G * chi + I * sqrt(max(cos_theta, 0.0)));
    }
    return out_rgb * sky.constant_rgb.w;
}

// Sky radiance without the sun disc, for a unit view direction in east-north-up.
vec3 sky_radiance(vec3 view) {
    int model = int(sky.header.x);
    if (model == 0) return sky.constant_rgb.rgb;
    float cos_theta = clamp(view.z, 0.0, 1.0);
    vec3 view_h = normalize(vec3(view.xy, cos_theta) + vec3(0.0, 0.0, 1e-30));
    vec3 sun_h = normalize(vec3(sky.sun_true.xy, max(sky.sun_true.z, 0.0)) + vec3(0.0, 0.0, 1e-30));
    float gamma = acos(clamp(dot(view_h, sun_h), -1.0, 1.0));
    vec3 rgb = model == 1 ? preetham_rgb(max(cos_theta, 1e-6), gamma) : hosek_rgb(cos_theta, gamma);
    return gamut_map_constant_luminance(rgb * sky.header.y) + sky.night.rgb;
}

// The sun disc's radiance (Hosek-Wilkie 2013 solar model), zero outside it or below the horizon.
vec3 sun_disc(vec3 view) {
    if (int(sky.header.x) == 0) return vec3(0.0);
    float cos_gamma = dot(view, sky.sun_apparent.xyz);
    if (cos_gamma < sky.header.z || view.z < 0.0) return vec3(0.0);
    float sin2_gamma = max(1.0 - cos_gamma * cos_gamma, 0.0);
    float sin2_rho = sky.sun_apparent.w * sky.sun_apparent.w;
    float cos_psi = sqrt(max(1.0 - sin2_gamma / sin2_rho, 0.0));
    float x = asin(clamp(view.z, -1.0, 1.0)) - sky.header.w;
    // The polynomial Σ_k Σ_j a_kj x^k cos_psi^j by Horner's rule in both variables (pow()
    // costs an exp and a log each on a CPU driver, for every pixel the compiler predicates).
    vec3 rgb;
    for (int c = 0; c < 3; ++c) {
        float sum = 0.0;
        for (int k = 3; k >= 0; --k) {
            float inner = 0.0;
            for (int j = 5; j >= 0; --j) inner = inner * cos_psi + solar_coefficient((c * 4 + k) * 6 + j);
            sum = sum * x + inner;
        }
        rgb[c] = sum;
    }
    return max(rgb, vec3(0.0)) * sky.constant_rgb.w;
}

#endif
