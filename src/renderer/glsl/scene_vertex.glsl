// The scene's vertex layout (`Vertex` in src/scene/geometry.rs), declared whole in every
// vertex shader that draws the scene's vertex buffer, whichever fields it uses.
layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec3 in_albedo;   // base colour factor times COLOR_0, linear
layout(location = 3) in float in_alpha;   // their alpha
layout(location = 4) in vec2 in_uv;       // the material's texture coordinate
layout(location = 5) in uint in_material; // index into the material table
