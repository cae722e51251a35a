//! `hsm`: hybrid shadow maps, the seed research's method. Cascades (practical split, stable)
//! whose slices are each a layered variance map: layer bounds from the slice's own caster-depth
//! distribution, at its median for two layers ("medium bounding", computed in compute from a
//! histogram), layers overlapping and blended across their boundaries ("layer overlapping"),
//! moments Gaussian-filtered in compute.
//!
//! The lookup (`hsm.comp`) keeps the cascades' depth maps too. Where the moments settle the lit
//! fraction (`twin::moments::moments_settle`: the receiver far in front of or behind
//! everything the filter saw, measured in the spread of what it saw) they answer alone; where
//! the receiver lies among the surfaces the filter saw, Chebyshev's bound can bleed, and
//! CSM's PCF over the depth map decides. So HSM is never less accurate than the CSM it is
//! built on; it pays for PCF at shadow edges and on receivers whose own surface spreads in
//! depth under the filter (about 6% of the default scene's pixels).

use crate::renderer::shadows::maps::twin::filter::MomentKind;
use crate::renderer::shadows::maps::{LayerBounds, Lookup, Plan};
use crate::scene::shadow_settings::ShadowsDesc;
use crate::scene::ShadowTechnique;

pub fn plan(s: &ShadowsDesc) -> Plan {
    Plan {
        technique: ShadowTechnique::Hsm,
        cascades: s.cascades,
        layers: s.layers,
        moments: Some(MomentKind::Layered),
        layer_bounds: LayerBounds::Quantiles,
        blur_radius: s.blur_radius_texels,
        lookup: Lookup::Hsm,
    }
}
