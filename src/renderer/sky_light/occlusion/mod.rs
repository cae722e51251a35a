//! Sky occlusion: the visible sky's SH transfer per receiver element (`sky-occlusion`, kept while
//! the geometry stays) and each element's sky irradiance (`sky-element-irradiance`); `twin` is
//! the CPU twin.

pub mod twin;
