// Compute dispatches over more than 65535 work groups spread over y (`renderer::dispatch`).
#ifndef DAYLIT_DISPATCH_GLSL
#define DAYLIT_DISPATCH_GLSL

// Linear invocation index of a dispatch that may spread over y beyond 65535 groups in x.
uint linear_invocation(uint local_size) {
    return gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * local_size;
}

#endif
