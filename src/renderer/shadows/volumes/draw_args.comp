#version 450
#extension GL_GOOGLE_include_directive : require
// One invocation: the indirect draws of the stencil pass from the counts (sides by depth-pass
// and depth-fail, near caps, dark caps by mode). If the lists overflowed, nothing is drawn and
// the overflow counter says so; the host then fails the frame with the figures.
#include "volumes.glsl"
layout(local_size_x = 1) in;
layout(binding = 0, std430) readonly buffer Frame { VolumeFrame frame; };
layout(binding = 1, std430) buffer Counters { uint counters[]; };
// 0: sides depth-pass, 4: sides depth-fail (VkDrawIndirectCommand); 8: near caps, 13: dark caps
// depth-pass, 18: dark caps depth-fail (VkDrawIndexedIndirectCommand).
layout(binding = 2, std430) writeonly buffer DrawArgs { uint args[23]; };

void main() {
    uint quads = frame.capacity.x, caps = frame.capacity.y;
    uint pass_q = counters[COUNT_DEPTH_PASS_QUADS], fail_q = counters[COUNT_DEPTH_FAIL_QUADS];
    uint near = counters[COUNT_NEAR_CAPS];
    uint dark_p = counters[COUNT_DARK_CAPS_PASS], dark_f = counters[COUNT_DARK_CAPS_FAIL];
    if (pass_q + fail_q > quads || near > caps || dark_p + dark_f > caps) {
        counters[COUNT_OVERFLOW] = 1u;
    }
    bool ok = counters[COUNT_OVERFLOW] == 0u;
    args[0] = ok ? 6u * pass_q : 0u; args[1] = 1u; args[2] = 0u; args[3] = 0u;
    args[4] = ok ? 6u * fail_q : 0u; args[5] = 1u; args[6] = ok ? 6u * (quads - fail_q) : 0u; args[7] = 0u;
    args[8] = ok ? 3u * near : 0u; args[9] = 1u; args[10] = 0u; args[11] = 0u; args[12] = 0u;
    args[13] = ok ? 3u * dark_p : 0u; args[14] = 1u; args[15] = 0u; args[16] = 0u; args[17] = 0u;
    args[18] = ok ? 3u * dark_f : 0u; args[19] = 1u; args[20] = ok ? 3u * (caps - dark_f) : 0u; args[21] = 0u; args[22] = 0u;
}
