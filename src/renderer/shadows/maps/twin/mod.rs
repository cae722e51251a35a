//! Shadow maps as plain math, without Vulkan: the sun's fitted frusta and cascades
//! (`frusta`), the moment math of the filterable maps (`moments`), and the CPU twins of the
//! compute filters. The GPU techniques in `renderer::shadows::maps` use the same formulas.

pub mod filter;
pub mod frusta;
pub mod kernels;
pub mod moments;
