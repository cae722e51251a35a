//! `csm`: cascaded shadow maps. `cascades` maps split by the practical scheme (`lambda`), each
//! fitted to its slice of the view and stable (radius quantised, origin snapped to texels) unless
//! `stable = false`, blended across seams (`cascade_blend`), with PCF or VSM inside each
//! (`csm_filter`).

use crate::renderer::shadows::maps::twin::filter::MomentKind;
use crate::renderer::shadows::maps::{Lookup, Plan};
use crate::scene::shadow_settings::{CsmFilter, ShadowsDesc};
use crate::scene::ShadowTechnique;

pub fn plan(s: &ShadowsDesc) -> Plan {
    let vsm = s.csm_filter == CsmFilter::Vsm;
    Plan {
        technique: ShadowTechnique::Csm,
        cascades: s.cascades,
        layers: 1,
        moments: vsm.then_some(MomentKind::Vsm),
        blur_radius: if vsm { s.blur_radius_texels } else { 0 },
        lookup: if vsm { Lookup::Vsm } else { Lookup::Pcf },
    }
}
