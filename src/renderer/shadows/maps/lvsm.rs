//! `lvsm`: layered variance shadow maps (Lauritzen & McCool 2008). One map whose depth range is
//! split into `layers` even layers; each layer stores the moments of its own warp of depth, so
//! occluders in other layers cannot bleed light into it. Receivers in the `layer_overlap` band
//! blend the two layers.

#[allow(unused_imports)]
use crate::renderer::shadows::maps::twin::filter::MomentKind;
use crate::renderer::shadows::maps::{Lookup, Plan};
use crate::scene::shadow_settings::ShadowsDesc;
use crate::scene::ShadowTechnique;

pub fn plan(s: &ShadowsDesc) -> Plan {
    let _ = s;
    Plan {
        technique: ShadowTechnique::Lvsm,
        cascades: 1,
        layers: s.layers,
        moments: Some(MomentKind::Layered),
        blur_radius: s.blur_radius_texels,
        lookup: Lookup::Layered,
    }
}
