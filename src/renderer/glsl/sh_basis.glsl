// The real SH basis Y_lm for l <= 2 at a unit direction (`sky::sh::basis`), shared by the
// sky's projection and sky occlusion's transfers.
#ifndef DAYLIT_SH_BASIS_GLSL
#define DAYLIT_SH_BASIS_GLSL
void sh_basis(vec3 d, out float y[9]) {
    y[0] = 0.282095;
    y[1] = 0.488603 * d.y;
    y[2] = 0.488603 * d.z;
    y[3] = 0.488603 * d.x;
    y[4] = 1.092548 * d.x * d.y;
    y[5] = 1.092548 * d.y * d.z;
    y[6] = 0.315392 * (3.0 * d.z * d.z - 1.0);
    y[7] = 1.092548 * d.x * d.z;
    y[8] = 0.546274 * (d.x * d.x - d.y * d.y);
}
#endif
