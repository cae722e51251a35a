// Radiosity caster culling's shared parts (`sky_light::radiosity::culling::twin`): the flags per element side,
// the view volume, the order-keeping float bits of the receiver bounds.
#ifndef DAYLIT_CULLING_GLSL
#define DAYLIT_CULLING_GLSL
const uint RECEIVER = 1u;
const uint SENDER = 2u;
const uint BOUND_SLOTS = 64u;

// Mirrors `culling::plane_margin`: a box is outside a plane n · x + d >= 0 only by more than
// this margin for the rounding of the plane and the box.
float plane_margin(float d) { return 1e-3 + 1e-6 * abs(d); }

uint ordered(float x) {
    uint b = floatBitsToUint(x);
    return (b & 0x80000000u) != 0u ? ~b : b | 0x80000000u;
}

float from_ordered(uint o) {
    return uintBitsToFloat((o & 0x80000000u) != 0u ? o & 0x7FFFFFFFu : ~o);
}

// The own grid elements of a triangle with `steps` steps (`culling::own_elements`).
uint own_elements(uint steps) { return (steps + 1u) * (steps + 2u) / 2u - 3u; }
#endif
