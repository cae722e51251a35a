//! The configurations `bench shadows` measures: every technique at its defaults, and each one's
//! main parameters swept one at a time around them (resolution 512..4096, cascades 1..4,
//! layers 1..4, blur radius, kernel and its taps, sample sets, fp16 and fp32 moments).

use crate::renderer::shadows::maps::twin::moments::MomentFormat;
use crate::scene::shadow_settings::{CsmFilter, PcfKernel, ShadowsDesc, SoftProjection};
use crate::scene::ShadowTechnique;

/// Adds a configuration: its label and how it changes the defaults.
type AddConfig<'a> = dyn FnMut(&str, &dyn Fn(&mut ShadowsDesc)) + 'a;

/// One configuration: a technique and the settings it runs with, named by what differs from
/// the defaults.
#[derive(Debug, Clone)]
pub struct Config {
    pub technique: ShadowTechnique,
    /// What this configuration changes, e.g. "resolution=4096"; "defaults" when nothing.
    pub label: String,
    pub shadows: ShadowsDesc,
}

/// The configurations for `techniques`; with `quick`, each technique at its defaults only.
pub fn configurations(base: &ShadowsDesc, techniques: &[ShadowTechnique], quick: bool) -> Vec<Config> {
    let mut out = Vec::new();
    for &t in techniques {
        let mut at = |label: &str, change: &dyn Fn(&mut ShadowsDesc)| {
            let mut shadows = base.clone();
            shadows.technique = t;
            change(&mut shadows);
            out.push(Config { technique: t, label: label.to_string(), shadows });
        };
        at("defaults", &|_| {});
        if quick {
            continue;
        }
        let resolutions = |at: &mut AddConfig, sizes: &[u32]| {
            for &r in sizes {
                at(&format!("resolution={r}"), &move |s| s.resolution = r);
            }
        };
        let fp16 = |s: &mut ShadowsDesc| s.moment_format = MomentFormat::Fp16;
        match t {
            ShadowTechnique::Ssm => resolutions(&mut at, &[512, 1024, 4096]),
            ShadowTechnique::Pcf => {
                resolutions(&mut at, &[1024, 4096]);
                at("kernel=grid", &|s| s.pcf_kernel = PcfKernel::Grid);
                for taps in [8, 32] {
                    at(&format!("taps={taps}"), &move |s| s.pcf_taps = taps);
                }
                at("radius=3", &|s| s.pcf_radius_texels = 3.0);
            }
            ShadowTechnique::Vsm => {
                resolutions(&mut at, &[1024, 4096]);
                for blur in [0, 4] {
                    at(&format!("blur={blur}"), &move |s| s.blur_radius_texels = blur);
                }
                at("fp16", &fp16);
            }
            ShadowTechnique::Lvsm => {
                for layers in [1, 3, 4] {
                    at(&format!("layers={layers}"), &move |s| s.layers = layers);
                }
                at("fp16", &fp16);
            }
            ShadowTechnique::Csm => {
                for cascades in [1, 2, 3] {
                    at(&format!("cascades={cascades}"), &move |s| s.cascades = cascades);
                }
                resolutions(&mut at, &[512, 1024, 4096]);
                at("filter=vsm", &|s| s.csm_filter = CsmFilter::Vsm);
                at("unstable", &|s| s.stable = false);
            }
            ShadowTechnique::Hsm => {
                for cascades in [1, 2, 3] {
                    at(&format!("cascades={cascades}"), &move |s| s.cascades = cascades);
                }
                for layers in [1, 3, 4] {
                    at(&format!("layers={layers}"), &move |s| s.layers = layers);
                }
                resolutions(&mut at, &[1024, 4096]);
                for blur in [0, 4] {
                    at(&format!("blur={blur}"), &move |s| s.blur_radius_texels = blur);
                }
                at("fp16", &fp16);
            }
            ShadowTechnique::Evsm | ShadowTechnique::Msm => {
                resolutions(&mut at, &[1024, 4096]);
                at("fp16", &fp16);
            }
            ShadowTechnique::Pcss => {
                for (blocker, filter) in [(8, 12), (32, 48)] {
                    at(&format!("taps={blocker}/{filter}"), &move |s| {
                        s.pcss_blocker_taps = blocker;
                        s.pcss_filter_taps = filter;
                    });
                }
            }
            ShadowTechnique::ProjectionSoft => {
                // The default is the geometric set; the other is the uniform one.
                let other = match base.projection_soft {
                    SoftProjection::Geometric => SoftProjection::Uniform,
                    SoftProjection::Uniform => SoftProjection::Geometric,
                };
                at(&format!("samples={}", sample_set_name(other)), &move |s| s.projection_soft = other);
            }
            ShadowTechnique::None | ShadowTechnique::Volumes | ShadowTechnique::Projection => {}
        }
    }
    out
}

pub fn sample_set_name(s: SoftProjection) -> &'static str {
    match s {
        SoftProjection::Uniform => "uniform-360",
        SoftProjection::Geometric => "geometric-255",
    }
}

/// The techniques the bench measures by default: every one that shadows.
pub fn all_techniques() -> Vec<ShadowTechnique> {
    ShadowTechnique::ALL.iter().copied().filter(|&t| t != ShadowTechnique::None).collect()
}

#[cfg(test)]
mod tests {
    use crate::cli::bench::shadows::sweep::*;

    #[test]
    fn every_technique_runs_at_its_defaults_and_the_sweep_varies_one_thing_each() {
        let base = ShadowsDesc::default();
        let quick = configurations(&base, &all_techniques(), true);
        assert_eq!(quick.len(), all_techniques().len());
        assert!(quick.iter().all(|c| c.label == "defaults"));
        let full = configurations(&base, &all_techniques(), false);
        let hsm: Vec<_> = full.iter().filter(|c| c.technique == ShadowTechnique::Hsm).collect();
        // Cascades 1..4 and layers 1..4 are all there (the defaults give 4 and 2).
        for n in 1..=4 {
            assert!(hsm.iter().any(|c| c.shadows.cascades == n && c.shadows.layers == base.layers));
            assert!(hsm.iter().any(|c| c.shadows.layers == n && c.shadows.cascades == base.cascades));
        }
        let resolutions: Vec<u32> =
            full.iter().filter(|c| c.technique == ShadowTechnique::Ssm).map(|c| c.shadows.resolution).collect();
        for r in [512, 1024, 2048, 4096] {
            assert!(resolutions.contains(&r));
        }
        assert!(full.iter().all(|c| c.shadows.technique == c.technique));
    }
}
