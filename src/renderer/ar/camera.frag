#version 450
#extension GL_GOOGLE_include_directive : require
// An AR frame without a pose: the camera frame as it is (its lens taken out where it has one),
// one fragment a pixel of the presentable image, the frame fitted into it. The codes go out
// as they came (the UNORM attachment stores code / 255 as the code); the CPU path shows the
// same bytes.
layout(push_constant, std430) uniform CameraFrameConstants {
    uvec4 size;
    vec4 target_to_frame;  // the frame's pixel under a target pixel: (target - xy) * zw
} pc;
layout(binding = 0, r32ui) uniform readonly uimage2D camera_words;
#include "camera_words.glsl"
layout(location = 0) out vec4 colour;

void main() {
    ivec2 p = ivec2((gl_FragCoord.xy - pc.target_to_frame.xy) * pc.target_to_frame.zw);
    p = clamp(p, ivec2(0), ivec2(pc.size.xy) - 1);
    uvec3 camera = camera_pixel(uint(p.y) * pc.size.x + uint(p.x));
    colour = vec4(vec3(camera) / 255.0, 1.0);
}
