//! `hsm`: hybrid shadow maps, the seed research's method. Cascades (practical split, stable)
//! whose slices are each a layered variance map: layer bounds from the slice's own caster-depth
//! distribution, at its median for two layers ("medium bounding", computed in compute from a
//! histogram), layers overlapping and blended across their boundaries ("layer overlapping"),
//! moments Gaussian-filtered in compute.

#[allow(unused_imports)]
use crate::renderer::shadows::maps::twin::filter::MomentKind;
use crate::renderer::shadows::maps::{LayerBounds, Lookup, Plan};
use crate::scene::shadow_settings::ShadowsDesc;
use crate::scene::ShadowTechnique;

pub fn plan(s: &ShadowsDesc) -> Plan {
    let _ = s;
    Plan {
        technique: ShadowTechnique::Hsm,
        cascades: s.cascades,
        layers: s.layers,
        moments: Some(MomentKind::Layered),
        layer_bounds: LayerBounds::Quantiles,
        blur_radius: s.blur_radius_texels,
        lookup: Lookup::Layered,
    }
}
