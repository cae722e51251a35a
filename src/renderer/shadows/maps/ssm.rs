//! `ssm`: plain shadow mapping. One map fitted to the view, one nearest-texel comparison per
//! pixel, with the slope-scaled and normal-offset biases in texels. The baseline: aliased,
//! hard-edged, cheap.

#[allow(unused_imports)]
use crate::renderer::shadows::maps::twin::filter::MomentKind;
use crate::renderer::shadows::maps::{Lookup, Plan};
use crate::scene::shadow_settings::ShadowsDesc;
use crate::scene::ShadowTechnique;

pub fn plan(s: &ShadowsDesc) -> Plan {
    let _ = s;
    Plan { technique: ShadowTechnique::Ssm, cascades: 1, layers: 1, moments: None, blur_radius: 0, lookup: Lookup::Ssm }
}
