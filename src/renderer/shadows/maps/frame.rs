//! The per-frame parameters every shadow-map pass reads (`MapFrame` in
//! `src/renderer/shadows/maps/shadowmap.glsl`), built from the fitted frusta, the scene's settings and the
//! camera.

use bytemuck::{Pod, Zeroable};
use glam::{DMat4, DVec4, Vec3};

use crate::renderer::shadows::maps::twin::frusta::{fit, FitInput, FitSettings, Fitted};
use crate::renderer::shadows::maps::twin::kernels::poisson_disc;
use crate::renderer::shadows::maps::twin::moments::{max_exponent, msm_bias};
use crate::renderer::shadows::maps::Plan;
use crate::renderer::shadows::volumes::twin;
use crate::scene::shadow_settings;
use crate::scene::Scene;

/// Mirrors `MapCascade`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct MapCascade {
    pub world_to_map: [[f32; 4]; 4],
    pub tile: [f32; 4],
    pub scale: [f32; 4],
    pub grid: [f32; 4],
}

/// Mirrors `MapFrame`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct MapFrameParams {
    pub to_sun: [f32; 4],
    pub camera_position: [f32; 4],
    pub camera_forward: [f32; 4],
    pub camera_right: [f32; 4],
    pub camera_up: [f32; 4],
    pub intrinsics: [f32; 4],
    pub counts: [u32; 4],
    pub bias: [f32; 4],
    pub filtering: [f32; 4],
    pub evsm: [f32; 4],
    pub taps: [u32; 4],
    pub cascades: [MapCascade; 4],
    pub poisson: [[f32; 4]; 64],
}

/// The casters' and visible receivers' bounds, as the fit takes them.
pub fn fit_input(scene: &Scene) -> FitInput {
    let g = &scene.geometry;
    let casters =
        g.objects.iter().filter(|o| o.casts_shadows && o.index_count > 0).map(|o| g.object_bounds(o)).collect();
    let camera = &scene.camera;
    let (frustum, near_corners) = (camera.frustum(), camera.near_corners());
    let depth = |p: glam::DVec3| (p - camera.position).dot(camera.forward);
    let view_depths = g
        .objects
        .iter()
        .filter(|o| o.receives_shadows && o.index_count > 0)
        .filter_map(|o| {
            let (lo, hi) = g.object_bounds(o);
            frustum.range_over_box(lo.as_dvec3(), hi.as_dvec3(), &near_corners, depth)
        })
        .reduce(|(a, b), (c, d)| (a.min(c), b.max(d)));
    FitInput { to_sun: scene.lighting.sun_direction.0, casters, receivers: twin::receivers_in_view(scene), view_depths }
}

pub fn fitted(scene: &Scene, plan: &Plan) -> Fitted {
    let s = &scene.file.shadows;
    let settings = FitSettings {
        cascades: plan.cascades,
        lambda: s.lambda,
        resolution: s.resolution,
        stable: s.stable,
        max_distance: s.max_distance_m,
    };
    fit(&scene.camera, &fit_input(scene), &settings)
}

/// The map's normalised coordinates to clip space for the depth pass: u, v in 0..1 to -1..1.
pub fn map_to_clip() -> DMat4 {
    DMat4::from_cols(
        DVec4::new(2.0, 0.0, 0.0, 0.0),
        DVec4::new(0.0, 2.0, 0.0, 0.0),
        DVec4::new(0.0, 0.0, 1.0, 0.0),
        DVec4::new(-1.0, -1.0, 0.0, 1.0),
    )
}

pub fn params(scene: &Scene, plan: &Plan, f: &Fitted) -> MapFrameParams {
    let s = &scene.file.shadows;
    let l = &scene.lighting;
    let c = &scene.camera;
    let v4 = |v: Vec3, w: f32| v.extend(w).to_array();
    let mut cascades = [MapCascade::zeroed(); 4];
    let res = s.resolution as f32;
    for (i, k) in f.cascades.iter().enumerate().take(4) {
        cascades[i] = MapCascade {
            world_to_map: k.world_to_map(&f.basis).as_mat4().to_cols_array_2d(),
            tile: [i as f32 * res, 0.0, res, 1.0 / res],
            scale: [
                k.texel_m(s.resolution) as f32,
                (k.hi.z - k.lo.z) as f32,
                f.splits[i] as f32,
                f.splits[i + 1] as f32,
            ],
            grid: {
                // Whole texels for stable cascades (their corners are snapped), kept to a
                // period of 4096 so f32 holds them exactly.
                let t = k.texel_m(s.resolution);
                let corner = |v: f64| (v / t).rem_euclid(4096.0) as f32;
                [corner(k.lo.x), corner(k.lo.y), 0.0, 0.0]
            },
        };
    }
    let mut poisson = [[0.0f32; 4]; 64];
    for (i, p) in poisson_disc(64).iter().enumerate() {
        poisson[i] = [p.x, p.y, 0.0, 0.0];
    }
    let format = s.moment_format;
    let [c_pos, c_neg] = s.evsm_exponents.map(|e| e.map(|v| v as f32)).unwrap_or([max_exponent(format); 2]);
    let tan_radius = (0.5 * l.sun_angular_diameter_deg).to_radians().tan() as f32;
    MapFrameParams {
        to_sun: v4(l.sun_direction.0, if l.sun_above_horizon() { 1.0 } else { 0.0 }),
        camera_position: v4(c.position.as_vec3(), 1.0),
        camera_forward: v4(c.forward.as_vec3(), 0.0),
        camera_right: v4(c.right.as_vec3(), 0.0),
        camera_up: v4(c.up.as_vec3(), 0.0),
        intrinsics: [c.fx as f32, c.fy as f32, c.cx as f32, c.cy as f32],
        counts: [plan.cascades, plan.layers, c.width, c.height],
        bias: [
            s.slope_bias_texels as f32,
            s.normal_offset_texels as f32,
            if s.receiver_plane_bias { 1.0 } else { 0.0 },
            s.cascade_blend as f32,
        ],
        filtering: [
            s.pcf_radius_texels as f32,
            s.min_variance as f32,
            s.light_bleeding as f32,
            s.msm_bias.map_or(msm_bias(format), |b| b as f32),
        ],
        evsm: [c_pos, c_neg, tan_radius, s.layer_overlap as f32],
        taps: [
            s.pcf_taps,
            matches!(s.pcf_kernel, shadow_settings::PcfKernel::Grid) as u32,
            s.pcss_blocker_taps,
            s.pcss_filter_taps,
        ],
        cascades,
        poisson,
    }
}
