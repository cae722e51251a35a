//! `msm`: moment shadow maps. Four moments of depth, blurred; the Hamburger reconstruction
//! (Peters & Klein 2015) with a moment bias per storage format (`msm_bias` overrides).

#[allow(unused_imports)]
use crate::renderer::shadows::maps::twin::filter::MomentKind;
use crate::renderer::shadows::maps::{Lookup, Plan};
use crate::scene::shadow_settings::ShadowsDesc;
use crate::scene::ShadowTechnique;

pub fn plan(s: &ShadowsDesc) -> Plan {
    let _ = s;
    Plan {
        technique: ShadowTechnique::Msm,
        cascades: 1,
        layers: 1,
        moments: Some(MomentKind::Msm),
        blur_radius: s.blur_radius_texels,
        lookup: Lookup::Msm,
    }
}
