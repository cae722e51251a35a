//! `pcss`: percentage-closer soft shadows. A blocker search over the region the sun's disc can
//! see through (`pcss_blocker_taps`), then PCF as wide as the penumbra the average blocker
//! implies for the sun's real angular size (`[sun] angular_diameter_deg`; `pcss_filter_taps`).
//! Measured against the disc-sun truth.

#[allow(unused_imports)]
use crate::renderer::shadows::maps::twin::filter::MomentKind;
use crate::renderer::shadows::maps::{Lookup, Plan};
use crate::scene::shadow_settings::ShadowsDesc;
use crate::scene::ShadowTechnique;

pub fn plan(s: &ShadowsDesc) -> Plan {
    let _ = s;
    Plan {
        technique: ShadowTechnique::Pcss,
        cascades: 1,
        layers: 1,
        moments: None,
        blur_radius: 0,
        lookup: Lookup::Pcss,
    }
}
