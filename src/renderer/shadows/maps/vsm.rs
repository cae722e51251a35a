//! `vsm`: variance shadow maps. One map of depth moments (E[d], E[d²]), Gaussian-blurred in
//! compute (`blur_radius_texels`), read bilinearly; Chebyshev's bound with a variance floor
//! (`min_variance`) and light-bleeding reduction (`light_bleeding`).

#[allow(unused_imports)]
use crate::renderer::shadows::maps::twin::filter::MomentKind;
use crate::renderer::shadows::maps::{Lookup, Plan};
use crate::scene::shadow_settings::ShadowsDesc;
use crate::scene::ShadowTechnique;

pub fn plan(s: &ShadowsDesc) -> Plan {
    let _ = s;
    Plan {
        technique: ShadowTechnique::Vsm,
        cascades: 1,
        layers: 1,
        moments: Some(MomentKind::Vsm),
        blur_radius: s.blur_radius_texels,
        lookup: Lookup::Vsm,
    }
}
