//! Differential rendering in ratio form (Debevec 1998; the ratio as in Blender's shadow
//! catcher): the real ground in the camera image is multiplied by r = L_with / L_without, the
//! ground's modelled radiance with the virtual objects over that without them, so the real
//! albedo cancels; then the virtual objects are drawn over, and the result re-encoded.
//!
//! For Lambertian ground with sun irradiance E_sun (at normal incidence, RGB), sky irradiance
//! E_sky (RGB) and the sun at cos θs:
//!   L_without = ρ/π (E_sun cos θs + E_sky),  L_with = ρ/π (E_sun cos θs V_sun + E_sky A_sky),
//! V_sun the sun's visibility past the virtual objects (the shadow technique's `visibility`),
//! A_sky the sky's. r differs per channel, so a shadow under a blue sky comes out bluish and
//! one at sunset warm, with no tuning knob. The camera's auto exposure is met by a per-frame
//! scale estimated from lit ground pixels against the modelled ground radiance.

use glam::Vec3;
use rayon::prelude::*;

use crate::ar::ArError;
use crate::shading::srgb_decode;

/// The light the ground gets without the virtual objects (linear RGB irradiance).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundLight {
    /// Sun irradiance at normal incidence.
    pub sun: Vec3,
    /// cos of the sun's zenith angle (≤ 0: the sun is down and only the sky lights).
    pub cos_sun_zenith: f32,
    /// Sky irradiance on the horizontal ground (the sun's disc excluded).
    pub sky: Vec3,
}

impl GroundLight {
    /// E_sun cos θs + E_sky: what the open ground receives.
    pub fn open(&self) -> Vec3 {
        self.sun * self.cos_sun_zenith.max(0.0) + self.sky
    }

    /// r per channel for a ground point with sun visibility `v_sun` and sky visibility
    /// `a_sky` (both 0..1): 1 where nothing is cast, never NaN (dark channels keep r = 1).
    pub fn ratio(&self, v_sun: f32, a_sky: f32) -> Vec3 {
        let (v, a) = (clamp01(v_sun), clamp01(a_sky));
        let with = self.sun * self.cos_sun_zenith.max(0.0) * v + self.sky * a;
        let without = self.open();
        Vec3::new(ratio(with.x, without.x), ratio(with.y, without.y), ratio(with.z, without.z))
    }
}

fn clamp01(x: f32) -> f32 {
    if x.is_finite() {
        x.clamp(0.0, 1.0)
    } else {
        1.0
    }
}

fn ratio(with: f32, without: f32) -> f32 {
    if without > 1e-12 && with.is_finite() {
        (with / without).clamp(0.0, 1.0)
    } else {
        1.0
    }
}

/// One output pixel's inputs: the camera's 8-bit sRGB, whether it is ground the ratio applies
/// to, the ground's visibilities there, and the virtual objects' linear radiance and coverage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelInputs {
    pub camera: [u8; 3],
    pub ground: bool,
    pub v_sun: f32,
    pub a_sky: f32,
    /// The virtual objects' radiance (scene units, before the exposure scale).
    pub object: Vec3,
    /// Their coverage of the pixel, 0..1.
    pub coverage: f32,
}

/// The composited pixel: the linearised camera colour, times r on ground, under the virtual
/// objects' radiance times `exposure` (scene radiance to camera linear units), re-encoded.
pub fn composite_pixel(light: &GroundLight, exposure: f32, p: &PixelInputs) -> [u8; 3] {
    let r = p.ground.then(|| light.ratio(p.v_sun, p.a_sky));
    compose(p.camera, r, p.object, p.coverage, exposure)
}

/// The camera pixel linearised, times `r` where it is ground, under `object` × `exposure`
/// at `coverage`, re-encoded to 8-bit sRGB. Never NaN: a bad coverage draws nothing, a bad
/// radiance is black, a bad exposure zero.
fn compose(camera: [u8; 3], r: Option<Vec3>, object: Vec3, coverage: f32, exposure: f32) -> [u8; 3] {
    let c = if coverage.is_finite() { coverage.clamp(0.0, 1.0) } else { 0.0 };
    // Open ground and pixels nothing covers come back as they were (decoding and encoding an
    // 8-bit value gives it back): most of a frame costs nothing.
    if c == 0.0 && r.is_none_or(|r| r == Vec3::ONE) {
        return camera;
    }
    let camera = Vec3::from_array(camera.map(decode8));
    let background = match r {
        Some(r) => camera * r,
        None => camera,
    };
    let exposure = if exposure.is_finite() && exposure > 0.0 { exposure } else { 0.0 };
    let object = Vec3::from_array(object.to_array().map(|v| if v.is_finite() { v.max(0.0) } else { 0.0 }));
    let out = background * (1.0 - c) + object * exposure * c;
    out.to_array().map(encode8)
}

/// The linear value of each 8-bit sRGB code, and the linear values halfway (in sRGB) between
/// neighbouring codes: decoding is a lookup and encoding a binary search, the same rounding as
/// `floor(srgb_encode(v) * 255 + 0.5)` without a `powf` per channel.
struct SrgbTables {
    decode: [f32; 256],
    thresholds: [f32; 255],
}

fn srgb_tables() -> &'static SrgbTables {
    static TABLES: std::sync::OnceLock<SrgbTables> = std::sync::OnceLock::new();
    TABLES.get_or_init(|| SrgbTables {
        decode: std::array::from_fn(|i| srgb_decode(i as f32 / 255.0)),
        thresholds: std::array::from_fn(|i| srgb_decode((i as f32 + 0.5) / 255.0)),
    })
}

/// The tables as the GPU composition reads them, so that it decodes and rounds to exactly the
/// same codes: for each code, its linear value and the halfway values below and above it (-1
/// below code 0 and 2 above code 255, past any linear value), and a pad: one texel a code.
pub fn srgb_table_floats() -> [[f32; 4]; 256] {
    let t = srgb_tables();
    std::array::from_fn(|c| {
        let below = if c > 0 { t.thresholds[c - 1] } else { -1.0 };
        let above = if c < 255 { t.thresholds[c] } else { 2.0 };
        [t.decode[c], below, above, 0.0]
    })
}

fn decode8(v: u8) -> f32 {
    srgb_tables().decode[usize::from(v)]
}

/// Linear 0..1 (clamped; NaN is 0) to the nearest 8-bit sRGB code.
fn encode8(v: f32) -> u8 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    srgb_tables().thresholds.partition_point(|&t| t <= v) as u8
}

/// One rendering of the scene from the camera's pose: linear HDR radiance (RGBA) and the view
/// depth (0 where no surface), row by row.
#[derive(Debug, Clone, Copy)]
pub struct Rendering<'a> {
    pub hdr: &'a [[f32; 4]],
    pub depth: &'a [f32],
}

/// How a pixel of the frame is composed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PixelKind {
    /// A real surface, the ground or a proxy of a real object (the scene without the virtual
    /// objects has a surface there, and the scene with them the same one): the camera pixel
    /// times r. A virtual object behind a proxy is hidden this way.
    Real,
    /// A virtual object is nearer than anything real: its radiance.
    Object,
    /// Neither (sky, or what the scene does not model): the camera pixel as it is.
    Background,
}

/// Where the two renderings' depths agree to this fraction, they see the same surface.
const SAME_SURFACE: f32 = 1e-3;

/// The depth the rendering without the virtual objects gives a pixel, 0 where what it sees
/// is a virtual object's surface: where it lights the G-buffer of the rendering with them, that
/// G-buffer's normal has w = 2 there (1 on real surfaces; `renderer::ar::frame`).
pub fn real_surface_depth(depth: f32, normal_w: f32) -> f32 {
    if normal_w > 1.5 {
        0.0
    } else {
        depth
    }
}

pub fn classify(with_depth: f32, without_depth: f32) -> PixelKind {
    let (d1, d0) = (finite_or_zero(with_depth), finite_or_zero(without_depth));
    if d1 > 0.0 && d0 > 0.0 && (d1 - d0).abs() <= SAME_SURFACE * d0 {
        PixelKind::Real
    } else if d1 > 0.0 && (d0 <= 0.0 || d1 < d0 * (1.0 - SAME_SURFACE)) {
        PixelKind::Object
    } else {
        PixelKind::Background
    }
}

fn finite_or_zero(x: f32) -> f32 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

/// The ratio r per channel of two radiances, 1 where nothing is cast (and where the ground
/// is dark or a value is not finite).
pub fn radiance_ratio(with: [f32; 4], without: [f32; 4]) -> Vec3 {
    Vec3::new(ratio(with[0], without[0]), ratio(with[1], without[1]), ratio(with[2], without[2]))
}

/// Where the frame's exposure comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ExposureMode {
    /// Estimated from the lit, unshadowed ground (`estimate_exposure`), else this value.
    Estimate { fallback: f32 },
    /// Known (a locked camera): scene radiance times this is the camera's linear value.
    Locked(f32),
}

/// A composited frame and what went into it.
#[derive(Debug, Clone)]
pub struct Composited {
    /// 8-bit sRGB, row by row.
    pub rgb: Vec<u8>,
    pub kinds: Vec<PixelKind>,
    /// The exposure the virtual objects were drawn with.
    pub exposure: f32,
    /// Whether it was estimated from this frame's ground.
    pub exposure_estimated: bool,
}

/// Differential rendering of a whole frame: `camera` (8-bit sRGB, RGB) with r = with / without
/// on its real ground and the virtual objects of `with` drawn over. The renderings are of the
/// scene with and without the virtual objects from the camera's pose, with its sun, shadow
/// technique and sky light; so r carries the shadow, the sky's occlusion and bounce light.
pub fn composite_frame(
    camera: &[u8],
    with: Rendering,
    without: Rendering,
    mode: ExposureMode,
) -> Result<Composited, ArError> {
    let n = camera.len() / 3;
    if camera.len() != 3 * n || [with.hdr.len(), without.hdr.len(), with.depth.len(), without.depth.len()] != [n; 4] {
        return Err(ArError::Image(format!(
            "composite: a {n}-pixel camera frame against renderings of {} and {} pixels",
            with.hdr.len(),
            without.hdr.len()
        )));
    }
    let kinds: Vec<PixelKind> = (0..n).map(|i| classify(with.depth[i], without.depth[i])).collect();
    let (exposure, exposure_estimated) = match mode {
        ExposureMode::Locked(k) => (k, false),
        ExposureMode::Estimate { fallback } => {
            let lit = (0..n).filter(|&i| kinds[i] == PixelKind::Real).filter_map(|i| {
                let r = radiance_ratio(with.hdr[i], without.hdr[i]);
                let model = Vec3::from_slice(&without.hdr[i][..3]);
                (r.min_element() > 0.999).then(|| ([camera[3 * i], camera[3 * i + 1], camera[3 * i + 2]], model))
            });
            match estimate_exposure(lit) {
                Some(k) => (k, true),
                None => (fallback, false),
            }
        }
    };
    let mut rgb = vec![0u8; 3 * n];
    // Rows of pixels in parallel: each output pixel reads only its own inputs.
    const CHUNK: usize = 4096;
    rgb.par_chunks_mut(3 * CHUNK).enumerate().for_each(|(chunk, out)| {
        for (j, px) in out.chunks_exact_mut(3).enumerate() {
            let i = chunk * CHUNK + j;
            let c = [camera[3 * i], camera[3 * i + 1], camera[3 * i + 2]];
            let composed = match kinds[i] {
                PixelKind::Real => compose(c, Some(radiance_ratio(with.hdr[i], without.hdr[i])), Vec3::ZERO, 0.0, 0.0),
                PixelKind::Object => compose(c, None, Vec3::from_slice(&with.hdr[i][..3]), 1.0, exposure),
                PixelKind::Background => c,
            };
            px.copy_from_slice(&composed);
        }
    });
    Ok(Composited { rgb, kinds, exposure, exposure_estimated })
}

/// The per-frame exposure: the scale from modelled ground radiance to the camera's linear
/// values, as the median over lit, unshadowed ground pixels of camera luminance over modelled
/// luminance (`modelled` per pixel: albedo/π · E, in scene units). None without such pixels.
/// Clipped (≥ 250) and near-black (≤ 5) camera pixels say nothing and are left out.
pub fn estimate_exposure(pairs: impl IntoIterator<Item = ([u8; 3], Vec3)>) -> Option<f32> {
    let luminance = |c: Vec3| c.dot(Vec3::new(0.2126, 0.7152, 0.0722));
    let mut ratios: Vec<f32> = pairs
        .into_iter()
        .filter(|(c, _)| c.iter().all(|&v| v < 250) && c.iter().any(|&v| v > 5))
        .filter_map(|(c, m)| {
            let camera = luminance(Vec3::from_array(c.map(decode8)));
            let model = luminance(m);
            (model > 1e-12 && model.is_finite()).then(|| camera / model)
        })
        .collect();
    if ratios.is_empty() {
        return None;
    }
    let middle = ratios.len() / 2;
    Some(*ratios.select_nth_unstable_by(middle, f32::total_cmp).1)
}

#[cfg(test)]
mod tests {
    use crate::ar::composite::*;
    use crate::shading::srgb_encode;

    #[test]
    fn the_srgb_tables_round_as_the_formula_does() {
        for code in 0..=255u8 {
            assert_eq!(encode8(decode8(code)), code);
            assert_eq!(decode8(code), srgb_decode(f32::from(code) / 255.0));
        }
        let mut off = 0;
        for i in 0..=100_000 {
            let v = i as f32 / 100_000.0;
            let formula = (srgb_encode(v) * 255.0 + 0.5).floor() as i32;
            let d = (i32::from(encode8(v)) - formula).abs();
            assert!(d <= 1, "{v}: {} against {formula}", encode8(v));
            off += d;
        }
        assert!(off <= 20, "{off} values a code apart (float rounding at the boundaries only)");
        assert_eq!((encode8(f32::NAN), encode8(-1.0), encode8(7.0)), (0, 0, 255));
    }

    const CLEAR_NOON: GroundLight =
        GroundLight { sun: Vec3::new(950.0, 900.0, 820.0), cos_sun_zenith: 0.8, sky: Vec3::new(90.0, 120.0, 180.0) };

    #[test]
    fn open_ground_is_left_as_the_camera_saw_it() {
        assert_eq!(CLEAR_NOON.ratio(1.0, 1.0), Vec3::ONE);
        for c in [[0u8, 0, 0], [12, 80, 200], [255, 255, 255], [128, 64, 32]] {
            let p = PixelInputs { camera: c, ground: true, v_sun: 1.0, a_sky: 1.0, object: Vec3::ZERO, coverage: 0.0 };
            assert_eq!(composite_pixel(&CLEAR_NOON, 1.0, &p), c, "sRGB round trip of {c:?}");
        }
    }

    #[test]
    fn a_shadow_under_a_clear_sky_is_bluish_and_albedo_cancels() {
        let r = CLEAR_NOON.ratio(0.0, 1.0);
        assert!(r.z > r.y && r.y > r.x, "blue is darkened least: {r}");
        // Two real albedos darken by the same factor (in linear terms).
        let dark = |c: [u8; 3]| {
            let p = PixelInputs { camera: c, ground: true, v_sun: 0.0, a_sky: 1.0, object: Vec3::ZERO, coverage: 0.0 };
            let out = composite_pixel(&CLEAR_NOON, 1.0, &p);
            let lin = |v: u8| srgb_decode(f32::from(v) / 255.0);
            (0..3).map(|i| lin(out[i]) / lin(c[i])).collect::<Vec<f32>>()
        };
        let (a, b) = (dark([200, 200, 200]), dark([90, 90, 90]));
        for i in 0..3 {
            assert!((a[i] - r[i]).abs() < 0.02 && (b[i] - r[i]).abs() < 0.03, "{a:?} {b:?} against {r}");
        }
        // At sunset (a low, warm sun) the shadow keeps more of the sky's blue still.
        let sunset =
            GroundLight { sun: Vec3::new(500.0, 250.0, 80.0), cos_sun_zenith: 0.1, sky: Vec3::new(20.0, 25.0, 40.0) };
        assert!(sunset.ratio(0.0, 1.0).x < sunset.ratio(0.0, 1.0).z);
    }

    #[test]
    fn the_sun_below_the_horizon_and_bad_inputs_give_finite_pixels() {
        let night = GroundLight { sun: Vec3::splat(800.0), cos_sun_zenith: -0.2, sky: Vec3::new(1.0, 1.5, 3.0) };
        assert_eq!(night.ratio(0.0, 1.0), Vec3::ONE, "no sun: its shadow changes nothing");
        assert!((night.ratio(0.0, 0.5) - Vec3::splat(0.5)).length() < 1e-6);
        let dark = GroundLight { sun: Vec3::ZERO, cos_sun_zenith: 0.5, sky: Vec3::ZERO };
        assert_eq!(dark.ratio(0.0, 0.0), Vec3::ONE);
        let p = PixelInputs {
            camera: [100, 100, 100],
            ground: true,
            v_sun: f32::NAN,
            a_sky: f32::INFINITY,
            object: Vec3::new(f32::NAN, f32::INFINITY, -1.0),
            coverage: f32::NAN,
        };
        assert_eq!(composite_pixel(&CLEAR_NOON, f32::NAN, &p), [100, 100, 100], "bad visibilities leave the ground");
        let q = PixelInputs { coverage: 1.0, ..p };
        assert_eq!(composite_pixel(&CLEAR_NOON, 1.0, &q), [0, 0, 0], "a non-finite or negative radiance is black");
    }

    #[test]
    fn a_frame_is_composed_by_what_each_pixel_sees() {
        // Four pixels: open ground, shadowed ground, a virtual object, sky.
        let camera = [120u8, 110, 100, 120, 110, 100, 10, 10, 10, 200, 220, 250];
        let without_hdr = [[2.0, 2.0, 2.0, 1.0], [2.0, 2.0, 2.0, 1.0], [2.0, 2.0, 2.0, 1.0], [5.0, 6.0, 9.0, 1.0]];
        let with_hdr = [[2.0, 2.0, 2.0, 1.0], [0.5, 0.6, 0.8, 1.0], [0.3, 0.2, 0.1, 1.0], [5.0, 6.0, 9.0, 1.0]];
        let (without_depth, with_depth) = ([3.0, 3.0, 3.0, 0.0], [3.0, 3.0002, 2.5, 0.0]);
        let with = Rendering { hdr: &with_hdr, depth: &with_depth };
        let without = Rendering { hdr: &without_hdr, depth: &without_depth };
        let out = composite_frame(&camera, with, without, ExposureMode::Locked(0.5)).unwrap();
        assert_eq!(out.kinds, [PixelKind::Real, PixelKind::Real, PixelKind::Object, PixelKind::Background]);
        assert_eq!(&out.rgb[0..3], &camera[0..3], "open ground is untouched");
        assert_eq!(&out.rgb[9..12], &camera[9..12], "the sky is untouched");
        let lin = |v: u8| srgb_decode(f32::from(v) / 255.0);
        for (c, r) in [(0, 0.25), (1, 0.3), (2, 0.4)] {
            assert!((lin(out.rgb[3 + c]) / lin(camera[c]) - r).abs() < 0.02, "channel {c}: {:?}", &out.rgb[3..6]);
        }
        assert!((lin(out.rgb[6]) - 0.15).abs() < 0.005, "the object at exposure 0.5: {:?}", &out.rgb[6..9]);
        // Estimated: the open ground says camera = k · model.
        let est = composite_frame(&camera, with, without, ExposureMode::Estimate { fallback: 9.0 }).unwrap();
        assert!(est.exposure_estimated && (est.exposure - lin(110) / 2.0).abs() < 0.01, "{}", est.exposure);
        let bad = composite_frame(&camera[..9], with, without, ExposureMode::Locked(1.0));
        assert!(bad.unwrap_err().to_string().contains("3-pixel camera frame"));
        // Non-finite renderings compose to finite pixels.
        let nan = [[f32::NAN; 4]; 4];
        let depth_nan = [f32::NAN, 3.0, f32::INFINITY, 0.0];
        let odd = Rendering { hdr: &nan, depth: &depth_nan };
        let out = composite_frame(&camera, odd, without, ExposureMode::Estimate { fallback: f32::NAN }).unwrap();
        assert_eq!(out.rgb.len(), 12);
    }

    #[test]
    fn the_exposure_scale_is_recovered_from_lit_ground() {
        // Ground of albedo 0.3 under CLEAR_NOON, seen by a camera scaling radiance by 0.0012.
        let modelled = CLEAR_NOON.open() * 0.3 / std::f32::consts::PI;
        let k = 0.0012;
        let pixels: Vec<([u8; 3], Vec3)> = (0..200)
            .map(|i| {
                let shade = 0.9 + 0.2 * (i as f32 / 200.0);
                let lin = modelled * k * shade;
                let c = lin.to_array().map(|v| (srgb_encode(v.min(1.0)) * 255.0 + 0.5) as u8);
                (c, modelled * shade)
            })
            .chain(std::iter::once(([255, 255, 255], modelled)))
            .collect();
        let estimate = estimate_exposure(pixels).unwrap();
        assert!((estimate / k - 1.0).abs() < 0.03, "{estimate} against {k}");
        assert_eq!(estimate_exposure(Vec::new()), None);
        assert_eq!(estimate_exposure(vec![([255, 255, 255], modelled)]), None, "clipped pixels say nothing");
    }

    #[test]
    fn the_gpu_tables_hold_each_code_between_its_halfway_values() {
        let t = srgb_table_floats();
        for (code, [linear, below, above, _]) in t.iter().copied().enumerate() {
            assert!(below < linear && linear < above, "code {code}: {below} {linear} {above}");
            // A halfway value rounds up, as the GPU's `encode8` takes it.
            assert_eq!(encode8(below.max(0.0)), code as u8);
            assert_eq!(encode8(above.min(1.0)), (code + 1).min(255) as u8);
        }
    }
}
