//! `evsm`: exponential variance shadow maps (EVSM4). Moments of the positive and negative
//! exponential warps of depth, exponents clamped to what the storage format holds (c < 44.36 in
//! fp32, < 5.54 in fp16; `evsm_exponents` overrides); the smaller of the two bounds.

#[allow(unused_imports)]
use crate::renderer::shadows::maps::twin::filter::MomentKind;
use crate::renderer::shadows::maps::{Lookup, Plan};
use crate::scene::shadow_settings::ShadowsDesc;
use crate::scene::ShadowTechnique;

pub fn plan(s: &ShadowsDesc) -> Plan {
    let _ = s;
    Plan {
        technique: ShadowTechnique::Evsm,
        cascades: 1,
        layers: 1,
        moments: Some(MomentKind::Evsm),
        blur_radius: s.blur_radius_texels,
        lookup: Lookup::Evsm,
    }
}
