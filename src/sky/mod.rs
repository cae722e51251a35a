//! Sky models: the Perez/Preetham fit and Hosek-Wilkie, colour conversion, the CIE standard
//! skies they are compared against, and the renderer-safe evaluation (`model`) that stays
//! finite, continuous and non-negative everywhere. Plain math: never touches Vulkan.

pub mod cie;
pub mod colour;
pub mod hosek;
pub mod lut;
pub mod model;
pub mod preetham;
pub mod sh;
