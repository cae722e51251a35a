//! The sky passes: `sky-background` paints the sky and the sun disc behind the geometry (effect
//! *sky*), `sky-sh` projects the sky onto 9 SH coefficients for sky light (effect *sky light*).
//! Both evaluate `SkyParams`, built here from `sky::model::Sky` once per frame; the CPU twin
//! evaluates the same `Sky` in f64.

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use super::compute_pass::{self, Dispatch};
use super::context::RecordCtx;
use super::gbuffer::Gbuffer;
use super::Pipelines;
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};
use crate::scene::Scene;
use crate::sky::hosek::{self, SOLAR_RGB_SCALE};
use crate::sky::model::{Evaluator, Sky, HOSEK_TO_KCD, NIGHT};

/// Mirrors `SkyParams` in `shaders/include/sky.glsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct SkyParams {
    pub header: [f32; 4],
    pub sun_true: [f32; 4],
    pub sun_apparent: [f32; 4],
    pub constant_rgb: [f32; 4],
    pub night: [f32; 4],
    pub zenith: [f32; 4],
    pub perez: [[f32; 4]; 6],
    pub hosek: [[f32; 4]; 9],
    pub solar: [[f32; 4]; 18],
}

/// Mirrors `shaders/include/view_constants.glsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct ViewConstants {
    pub right: [f32; 4],
    pub up: [f32; 4],
    pub forward: [f32; 4],
    pub intrinsics: [f32; 4],
    pub east: [f32; 4],
    pub north: [f32; 4],
    pub size: [u32; 4],
}

impl SkyParams {
    pub fn new(sky: &Sky) -> Self {
        let v4 = |v: glam::DVec3, w: f64| [v.x as f32, v.y as f32, v.z as f32, w as f32];
        let rho = hosek::SUN_ANGULAR_RADIUS_DEG.to_radians();
        let mut p = SkyParams::zeroed();
        let kind = match sky.evaluator {
            Evaluator::Constant(_) => 0.0,
            Evaluator::Preetham(_) => 1.0,
            Evaluator::Hosek(_) => 2.0,
        };
        // The solar polynomial of the segment holding the apparent sun's centre.
        let h = sky.sun_apparent.z.clamp(0.0, 1.0).asin();
        let segment = ((45.0 * (2.0 * h / std::f64::consts::PI).cbrt()).floor() as usize).min(44);
        let x0 = std::f64::consts::FRAC_PI_2 * (segment as f64 / 45.0).powi(3);
        p.header = [kind, sky.fade as f32, rho.cos() as f32, x0 as f32];
        p.sun_true = v4(sky.sun_true, 0.0);
        p.sun_apparent = v4(sky.sun_apparent, rho.sin());
        let constant = match sky.evaluator {
            Evaluator::Constant(c) => c,
            _ => glam::DVec3::ZERO,
        };
        p.constant_rgb = v4(constant, HOSEK_TO_KCD);
        p.night = v4(NIGHT, 0.0);
        match &sky.evaluator {
            Evaluator::Preetham(s) => {
                p.zenith = [s.zenith_y as f32, s.zenith_x as f32, s.zenith_yc as f32, s.theta_sun as f32];
                for (k, perez) in [s.perez_y, s.perez_x, s.perez_yc].iter().enumerate() {
                    let c = perez.0;
                    p.perez[2 * k] = [c[0] as f32, c[1] as f32, c[2] as f32, c[3] as f32];
                    p.perez[2 * k + 1] = [c[4] as f32, perez.f(1.0, s.theta_sun) as f32, 0.0, 0.0];
                }
            }
            Evaluator::Hosek(s) => {
                for c in 0..3 {
                    let q = s.params[c];
                    p.hosek[3 * c] = [q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32];
                    p.hosek[3 * c + 1] = [q[4] as f32, q[5] as f32, q[6] as f32, q[7] as f32];
                    p.hosek[3 * c + 2] = [q[8] as f32, s.radiance[c] as f32, 0.0, 0.0];
                }
            }
            Evaluator::Constant(_) => {}
        }
        if kind != 0.0 {
            let coefficients = hosek::solar_segment(sky.solar_turbidity, segment);
            for (i, v) in coefficients.iter().enumerate() {
                p.solar[i / 4][i % 4] = (v * SOLAR_RGB_SCALE) as f32;
            }
        }
        p
    }
}

impl ViewConstants {
    pub fn new(scene: &Scene) -> Self {
        let c = &scene.camera;
        let (e, n) = scene.lighting.east_north();
        let v = |v: Vec3| v.extend(0.0).to_array();
        Self {
            right: v(c.right.as_vec3()),
            up: v(c.up.as_vec3()),
            forward: v(c.forward.as_vec3()),
            intrinsics: [c.fx as f32, c.fy as f32, c.cx as f32, c.cy as f32],
            east: v(e),
            north: v(n),
            size: [c.width, c.height, 0, 0],
        }
    }
}

pub const SH_BYTES: u64 = 9 * 16;

/// For passes whose shader declares no push constants.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct NoConstants;

pub struct SkyIds {
    /// Host-written per-frame parameters.
    pub params: ResourceId,
    pub sh: ResourceId,
}

/// Declares the sky parameter upload, the background pass and the SH projection.
pub fn add(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<Pipelines>>,
    gb: &Gbuffer,
    hdr: ResourceId,
) -> (SkyIds, SkyParams) {
    let params = SkyParams::new(&scene.lighting.sky);
    let ids = SkyIds {
        params: g.import_buffer("sky-params", std::mem::size_of::<SkyParams>() as u64),
        sh: g.buffer("sky-sh", SH_BYTES),
    };
    let view = ViewConstants::new(scene);
    compute_pass::add(
        g,
        "sky-background",
        Effect::Sky,
        pipes.map(|p| p.sky_background.clone()),
        &[(gb.view_depth, Access::ComputeRead), (hdr, Access::ComputeWrite), (ids.params, Access::ComputeRead)],
        view,
        Dispatch::Grid(view.size[0], view.size[1]),
    );
    compute_pass::add(
        g,
        "sky-sh",
        Effect::SkyLight,
        pipes.map(|p| p.sky_sh.clone()),
        &[(ids.params, Access::ComputeRead), (ids.sh, Access::ComputeWrite)],
        NoConstants,
        Dispatch::Grid(SH_THREADS, 1),
    );
    (ids, params)
}

/// `shaders/sky_sh.comp` runs one workgroup of this many invocations.
pub const SH_THREADS: u32 = 128;
