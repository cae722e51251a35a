//! `pcf`: percentage-closer filtering. One map; per pixel a kernel of bilinear comparisons
//! (`pcf_kernel`: a Poisson disc rotated per pixel, or a grid; `pcf_taps`, `pcf_radius_texels`),
//! each tap's depth moved along the receiver plane so wide kernels do not self-shadow.

#[allow(unused_imports)]
use crate::renderer::shadows::maps::twin::filter::MomentKind;
use crate::renderer::shadows::maps::{Lookup, Plan};
use crate::scene::shadow_settings::ShadowsDesc;
use crate::scene::ShadowTechnique;

pub fn plan(s: &ShadowsDesc) -> Plan {
    let _ = s;
    Plan { technique: ShadowTechnique::Pcf, cascades: 1, layers: 1, moments: None, blur_radius: 0, lookup: Lookup::Pcf }
}
