//! The `[shadows]` table: which technique, and every knob the techniques have, each with a
//! default that works without tuning and a range checked as the file is read.

use serde::{Deserialize, Deserializer};

#[derive(Debug, Clone, Copy, Deserialize, Default, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShadowTechnique {
    /// No occlusion: visibility is the sun-facing test alone.
    None,
    /// Stencil shadow volumes, silhouettes and extrusion in compute: exact hard shadows. The
    /// default, for a scene without `[shadows]` too: it agrees with the ray-traced truth on
    /// every scene tried, has no resolution, bias or reach to tune, and drops no caster.
    #[default]
    Volumes,
    /// One shadow map, one comparison per pixel.
    Ssm,
    /// Percentage-closer filtering over a kernel of comparisons.
    Pcf,
    /// Variance shadow map: filtered depth moments and Chebyshev's bound.
    Vsm,
    /// Layered variance shadow maps: the depth range split into layers.
    Lvsm,
    /// Cascaded shadow maps, PCF or VSM inside each cascade.
    Csm,
    /// Hybrid shadow maps: cascades whose slices are each layered, Gaussian-filtered VSMs.
    Hsm,
    /// Exponential variance shadow maps (EVSM4).
    Evsm,
    /// Moment shadow maps (four moments, Hamburger).
    Msm,
    /// Percentage-closer soft shadows: penumbrae from the sun's angular size.
    Pcss,
    /// Planar projection of the casters onto the ground.
    Projection,
    /// Projection from samples over the sun's disc.
    ProjectionSoft,
}

impl ShadowTechnique {
    pub const ALL: [ShadowTechnique; 13] = [
        ShadowTechnique::None,
        ShadowTechnique::Volumes,
        ShadowTechnique::Ssm,
        ShadowTechnique::Pcf,
        ShadowTechnique::Vsm,
        ShadowTechnique::Lvsm,
        ShadowTechnique::Csm,
        ShadowTechnique::Hsm,
        ShadowTechnique::Evsm,
        ShadowTechnique::Msm,
        ShadowTechnique::Pcss,
        ShadowTechnique::Projection,
        ShadowTechnique::ProjectionSoft,
    ];

    pub fn name(self) -> &'static str {
        match self {
            ShadowTechnique::None => "none",
            ShadowTechnique::Volumes => "volumes",
            ShadowTechnique::Ssm => "ssm",
            ShadowTechnique::Pcf => "pcf",
            ShadowTechnique::Vsm => "vsm",
            ShadowTechnique::Lvsm => "lvsm",
            ShadowTechnique::Csm => "csm",
            ShadowTechnique::Hsm => "hsm",
            ShadowTechnique::Evsm => "evsm",
            ShadowTechnique::Msm => "msm",
            ShadowTechnique::Pcss => "pcss",
            ShadowTechnique::Projection => "projection",
            ShadowTechnique::ProjectionSoft => "projection-soft",
        }
    }

    /// Soft techniques are measured against the disc sun, hard ones against the point sun.
    pub fn soft(self) -> bool {
        matches!(self, ShadowTechnique::Pcss | ShadowTechnique::ProjectionSoft)
    }

    /// Techniques that render a shadow map.
    pub fn uses_map(self) -> bool {
        !matches!(
            self,
            ShadowTechnique::None
                | ShadowTechnique::Volumes
                | ShadowTechnique::Projection
                | ShadowTechnique::ProjectionSoft
        )
    }
}

/// How silhouette edges are found (the seed research compares the two).
#[derive(Debug, Clone, Copy, Deserialize, Default, PartialEq, Eq, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum SilhouetteMethod {
    /// Each extended edge classifies its own triangles.
    #[default]
    PerEdge,
    /// Classify every triangle once, then compare across each edge.
    PerTriangle,
}

#[derive(Debug, Clone, Copy, Deserialize, Default, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum VolumeCounting {
    #[default]
    Auto,
    DepthPass,
    DepthFail,
}

/// PCF's tap pattern.
#[derive(Debug, Clone, Copy, Deserialize, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum PcfKernel {
    /// A Poisson disc of taps, rotated per quarter shadow texel (noise instead of banding, and
    /// locked to the world with stable cascades, so it does not crawl as the camera moves).
    #[default]
    Poisson,
    /// A square grid of taps.
    Grid,
}

/// What filters a CSM cascade.
#[derive(Debug, Clone, Copy, Deserialize, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CsmFilter {
    #[default]
    Pcf,
    Vsm,
}

/// How `projection-soft` spreads its light positions over the sun's disc.
#[derive(Debug, Clone, Copy, Deserialize, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SoftProjection {
    /// 360 samples spread evenly over the disc (a sunflower spiral).
    Uniform,
    /// The seed research's geometric progression: 8 rings of 1, 2, 4, ..., 128 samples (255).
    #[default]
    Geometric,
}

fn yes() -> bool {
    true
}

macro_rules! ranged {
    ($name:ident, $t:ty, $lo:expr, $hi:expr, $what:expr) => {
        fn $name<'de, D: Deserializer<'de>>(d: D) -> Result<$t, D::Error> {
            let v = <$t>::deserialize(d)?;
            if !(($lo as f64)..=($hi as f64)).contains(&(v as f64)) {
                return Err(serde::de::Error::custom(format!("{} {v} is outside {}..{}", $what, $lo, $hi)));
            }
            Ok(v)
        }
    };
}

ranged!(resolution, u32, 64, 8192, "shadows.resolution (texels)");
ranged!(cascades, u32, 1, 4, "shadows.cascades");
ranged!(unit, f64, 0.0, 1.0, "value");
ranged!(blend, f64, 0.0, 0.5, "shadows.cascade_blend");
ranged!(distance, f64, 1.0, 1e5, "shadows.max_distance_m");
ranged!(taps, u32, 1, 64, "taps");
ranged!(texels, f64, 0.0, 16.0, "texels");
ranged!(layers, u32, 1, 4, "shadows.layers");
ranged!(overlap, f64, 0.0, 0.5, "shadows.layer_overlap");
ranged!(blur, u32, 0, 8, "shadows.blur_radius_texels");
ranged!(variance, f64, 0.0, 1e-2, "shadows.min_variance");
ranged!(bleeding, f64, 0.0, 0.95, "shadows.light_bleeding");

fn plane_height<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    let v = f64::deserialize(d)?;
    if !(-1e5..=1e5).contains(&v) {
        return Err(serde::de::Error::custom(format!("shadows.receiving_plane_m {v} is outside -100000..100000")));
    }
    Ok(Some(v))
}

fn exponents<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 2]>, D::Error> {
    let v = <[f64; 2]>::deserialize(d)?;
    if v.iter().any(|c| !(0.0..=44.0).contains(c)) {
        return Err(serde::de::Error::custom(format!(
            "shadows.evsm_exponents {v:?} must lie in 0..44 (e^(2c) must stay finite in fp32)"
        )));
    }
    Ok(Some(v))
}

fn lambda<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    unit(d).map(Some)
}

fn resolve_size<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    let v = f64::deserialize(d)?;
    if !(1e-4..=1e4).contains(&v) {
        return Err(serde::de::Error::custom(format!("shadows.resolve_m {v} is outside 0.0001..10000 (metres)")));
    }
    Ok(Some(v))
}

fn msm_bias<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    let v = f64::deserialize(d)?;
    if !(0.0..=0.1).contains(&v) {
        return Err(serde::de::Error::custom(format!("shadows.msm_bias {v} is outside 0..0.1")));
    }
    Ok(Some(v))
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShadowsDesc {
    #[serde(default)]
    pub technique: ShadowTechnique,

    /// Shadow volumes: how silhouettes are found.
    #[serde(default)]
    pub silhouette: SilhouetteMethod,
    /// Shadow volumes: stop each volume where it leaves the receivers' bounds and close it
    /// with a dark cap (CC shadow volumes), instead of extruding to infinity.
    #[serde(default = "yes")]
    pub volume_clamp: bool,
    /// Shadow volumes: how volumes are counted. "auto" chooses per caster (depth-pass when the
    /// camera is provably outside its volume); the others force one method on every caster,
    /// to compare them (depth-pass is then wrong where the camera is in shadow).
    #[serde(default)]
    pub volume_counting: VolumeCounting,

    /// Shadow maps: texels along each side of each cascade's map.
    #[serde(default = "default_resolution", deserialize_with = "resolution")]
    pub resolution: u32,
    /// Cascades of `csm` and `hsm` (the others use one map).
    #[serde(default = "default_cascades", deserialize_with = "cascades")]
    pub cascades: u32,
    /// The practical split's blend: 1 logarithmic, 0 uniform. Default: 0.85, raised towards 1
    /// where the uniform part would put the first split past twice the logarithmic one (long
    /// views: 0.1 m to 5 km), see `shadows::maps::twin::frusta::auto_lambda`.
    #[serde(default, deserialize_with = "lambda")]
    pub lambda: Option<f64>,
    /// Stable cascades: radius quantised, origin snapped to texels (no shimmer).
    #[serde(default = "yes")]
    pub stable: bool,
    /// The fraction of each cascade's depth range blended into the next.
    #[serde(default = "default_blend", deserialize_with = "blend")]
    pub cascade_blend: f64,
    /// The farthest shadows reach, metres along the view.
    #[serde(default = "default_distance", deserialize_with = "distance")]
    pub max_distance_m: f64,
    #[serde(default)]
    pub pcf_kernel: PcfKernel,
    #[serde(default = "default_pcf_taps", deserialize_with = "taps")]
    pub pcf_taps: u32,
    #[serde(default = "default_pcf_radius", deserialize_with = "texels")]
    pub pcf_radius_texels: f64,
    #[serde(default)]
    pub csm_filter: CsmFilter,
    /// Layers of `lvsm` and `hsm`.
    #[serde(default = "default_layers", deserialize_with = "layers")]
    pub layers: u32,
    /// How far each layer reaches into its neighbours, as a fraction of its depth range;
    /// receivers in the overlap blend the two layers.
    #[serde(default = "default_overlap", deserialize_with = "overlap")]
    pub layer_overlap: f64,
    /// Radius of the Gaussian blur of the moments (σ = radius / 2).
    #[serde(default = "default_blur", deserialize_with = "blur")]
    pub blur_radius_texels: u32,
    /// The variance floor of the Chebyshev bound (normalised depth²).
    #[serde(default = "default_variance", deserialize_with = "variance")]
    pub min_variance: f64,
    /// Light-bleeding reduction: the bound's tail below this is cut.
    #[serde(default = "default_bleeding", deserialize_with = "bleeding")]
    pub light_bleeding: f64,
    #[serde(default = "default_format")]
    pub moment_format: MomentFormat,
    /// EVSM's positive and negative exponents; default: the largest the format holds.
    #[serde(default, deserialize_with = "exponents")]
    pub evsm_exponents: Option<[f64; 2]>,
    /// MSM's moment bias; default: per format.
    #[serde(default, deserialize_with = "msm_bias")]
    pub msm_bias: Option<f64>,
    #[serde(default = "default_blocker_taps", deserialize_with = "taps")]
    pub pcss_blocker_taps: u32,
    #[serde(default = "default_filter_taps", deserialize_with = "taps")]
    pub pcss_filter_taps: u32,
    /// Depth bias per unit of slope, in texels of the cascade in use.
    #[serde(default = "default_slope_bias", deserialize_with = "texels")]
    pub slope_bias_texels: f64,
    /// Receiver offset along the geometric normal, in texels of the cascade in use.
    #[serde(default = "default_normal_offset", deserialize_with = "texels")]
    pub normal_offset_texels: f64,
    /// The smallest caster whose shadow the map must resolve (metres): where a map's texel at
    /// the nearest shadowed receivers is wider, `render`, `view` and `bench` say so. Default:
    /// the thinnest caster in view, measured from the meshes (`shadows::maps::resolution`).
    #[serde(default, deserialize_with = "resolve_size")]
    pub resolve_m: Option<f64>,
    /// Receiver-plane depth bias for wide kernels (PCF, PCSS).
    #[serde(default = "yes")]
    pub receiver_plane_bias: bool,
    #[serde(default)]
    pub projection_soft: SoftProjection,
    /// Projection shadows: the height of the horizontal plane they fall on (metres). Default:
    /// the ground's (0) when the scene has a `[ground]`, else the lowest receiver in view.
    #[serde(default, deserialize_with = "plane_height")]
    pub receiving_plane_m: Option<f64>,
}

fn default_resolution() -> u32 {
    2048
}
fn default_cascades() -> u32 {
    4
}
fn default_blend() -> f64 {
    0.1
}
fn default_distance() -> f64 {
    300.0
}
fn default_pcf_taps() -> u32 {
    16
}
fn default_pcf_radius() -> f64 {
    1.5
}
fn default_layers() -> u32 {
    2
}
fn default_overlap() -> f64 {
    0.05
}
fn default_blur() -> u32 {
    2
}
fn default_variance() -> f64 {
    1e-6
}
fn default_bleeding() -> f64 {
    0.2
}
fn default_format() -> MomentFormat {
    MomentFormat::Fp32
}
fn default_blocker_taps() -> u32 {
    16
}
fn default_filter_taps() -> u32 {
    24
}
fn default_slope_bias() -> f64 {
    1.0
}
fn default_normal_offset() -> f64 {
    1.0
}

impl Default for ShadowsDesc {
    fn default() -> Self {
        // The defaults of a `[shadows]` table with nothing in it.
        toml::from_str("").expect("an empty [shadows] table takes every default")
    }
}

/// Storage precision of the moments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum MomentFormat {
    Fp32,
    Fp16,
}
