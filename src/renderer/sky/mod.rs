//! The sky passes: `sky-background` paints the sky and the sun disc behind the geometry (effect
//! *sky*; a graphics pass, `background.rs`, or the compute pass here), `sky-sh` projects the sky
//! onto 9 SH coefficients for sky light (effect *sky light*). Both evaluate `SkyParams`, built here from `sky::model::Sky` once per frame; the CPU twin
//! evaluates the same `Sky` in f64.

pub mod background;

use std::sync::Arc;

use ash::vk;
use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::gpu::shaders;
use crate::graph;
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};
use crate::renderer;
use crate::renderer::frame::compute_pass::{self, Dispatch};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::persistent::{usage, zeros, Imports, PersistentBuffer};
use crate::renderer::frame::pipeline_cache::PipelineCache;
use crate::renderer::frame::readback::{self, ReadInto};
use crate::renderer::gbuffer::Gbuffer;
use crate::scene::description::{SkyBackgroundMode, SkyLutMode};
use crate::scene::Scene;
use crate::sky::hosek::{self, SOLAR_RGB_SCALE};
use crate::sky::lut;
use crate::sky::model::{Evaluator, Sky, HOSEK_TO_KCD, NIGHT};

/// Mirrors `SkyParams` in `src/renderer/sky/sky.glsl`.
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
    /// The sky-view LUT: columns, rows, the sun's horizontal direction (east, north).
    pub lut: [f32; 4],
}

/// Mirrors `src/renderer/sky/view_constants.glsl`.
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
    /// The parameters of the scene's sky, with its LUT's layout.
    pub fn of(scene: &Scene) -> Self {
        let mut p = SkyParams::new(&scene.lighting.sky);
        let [w, h] = scene.file.sky.lut_size;
        let sun = lut::sun_horizontal(scene.lighting.sky.sun_true);
        p.lut = [w as f32, h as f32, sun[0], sun[1]];
        p
    }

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

#[derive(Debug, Clone, Copy)]
pub struct SkyIds {
    /// Host-written per-frame parameters.
    pub params: ResourceId,
    /// The sky's SH (kept across frames while the sky stays).
    pub sh: ResourceId,
    /// The sky-view LUT, when it is on.
    pub lut: Option<ResourceId>,
}

/// Bytes of the sky-view LUT (a vec4 per texel).
pub fn lut_bytes(scene: &Scene) -> u64 {
    let [w, h] = scene.file.sky.lut_size;
    (w as u64 * h as u64 * 16).max(16)
}

/// The sky-view LUT and the sky's SH, written on the GPU and kept while the sky stays (read
/// back by tests and for the frame's report: TRANSFER_SRC).
const KEPT: vk::BufferUsageFlags = usage(&[
    vk::BufferUsageFlags::STORAGE_BUFFER,
    vk::BufferUsageFlags::UNIFORM_BUFFER,
    vk::BufferUsageFlags::TRANSFER_SRC,
]);
pub const LUT: PersistentBuffer = PersistentBuffer { name: "sky-lut", usage: KEPT, contents: |s| zeros(lut_bytes(s)) };
pub const SH: PersistentBuffer = PersistentBuffer { name: "sky-sh", usage: KEPT, contents: |_| zeros(SH_BYTES) };

/// The sky's SH as the frame reports it (9 vec4, RGB used).
pub fn read_sh() -> ReadInto {
    readback::into(|_, bytes, _, frame| {
        let f = readback::floats(bytes);
        let mut sh = [[0.0; 3]; 9];
        for (k, c) in sh.iter_mut().enumerate() {
            *c = [f[4 * k], f[4 * k + 1], f[4 * k + 2]];
        }
        frame.sky_sh = Some(sh);
        Ok(())
    })
}

/// The sky-view LUT's texels (tests).
pub fn read_lut() -> ReadInto {
    readback::into(|_, bytes, _, frame| {
        frame.sky_lut = Some(readback::floats(bytes));
        Ok(())
    })
}

/// What the sky's LUT and SH depend on: the model's parameters (sun, turbidity, model), the
/// LUT's layout and whether it is used.
pub fn sky_key(scene: &Scene) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    bytemuck::bytes_of(&SkyParams::of(scene)).hash(&mut h);
    (scene.file.sky.lut == SkyLutMode::On).hash(&mut h);
    h.finish()
}

/// Declares the sky parameter upload, the LUT (or its reuse), the background pass and the SH
/// projection (or its reuse), and returns the parameters to upload. With `shared`, another
/// rendering of the same sky in this graph computed the parameters, LUT and SH: only the
/// background is declared, reading them.
#[allow(clippy::too_many_arguments)]
pub fn add(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    gb: &Gbuffer,
    hdr: ResourceId,
    reuse: &renderer::Reuse,
    imports: &mut Imports,
    shared: Option<SkyIds>,
) -> (SkyIds, Option<SkyParams>) {
    if let Some(ids) = shared {
        add_background(g, scene, pipes, gb, hdr, &ids);
        return (ids, None);
    }
    let params = SkyParams::of(scene);
    let sh = SH.import(g, SH_BYTES, imports);
    let mut ids =
        SkyIds { params: g.import_buffer("sky-params", std::mem::size_of::<SkyParams>() as u64), sh, lut: None };
    let unchanged = match reuse.sky_since {
        Some((key, frame)) if key == sky_key(scene) => Some(frame),
        _ => None,
    };
    fn reused(pass: graph::PassBuilder<'_, RecordCtx>, since: Option<u32>) -> graph::PassBuilder<'_, RecordCtx> {
        match since {
            Some(frame) => pass.reused(format!("sky unchanged since frame {frame}")),
            None => pass,
        }
    }
    let lut = (scene.file.sky.lut == SkyLutMode::On).then(|| {
        let [w, h] = scene.file.sky.lut_size;
        let lut = LUT.import(g, lut_bytes(scene), imports);
        compute_pass::add_with(
            g,
            "sky-lut",
            Effect::Sky,
            pipes.and_then(|p| p.compute("sky-lut", shaders::SKY_LUT_COMP)),
            &[(ids.params, Access::ComputeUniform), (lut, Access::ComputeWrite)],
            NoConstants,
            Dispatch::Grid(w, h),
            |p| reused(p.note(format!("{w}x{h}")), unchanged),
        );
        lut
    });
    ids.lut = lut;
    add_background(g, scene, pipes, gb, hdr, &ids);
    let mut sh_bindings = vec![(ids.params, Access::ComputeUniform), (ids.sh, Access::ComputeWrite)];
    if let Some(lut) = lut {
        sh_bindings.push((lut, Access::ComputeRead));
    }
    compute_pass::add_with(
        g,
        "sky-sh",
        Effect::SkyLight,
        pipes.and_then(|p| match lut {
            Some(_) => p.compute("sky-sh-lut", shaders::SKY_SH_LUT_COMP),
            None => p.compute("sky-sh", shaders::SKY_SH_COMP),
        }),
        &sh_bindings,
        NoConstants,
        Dispatch::Grid(SH_THREADS, 1),
        |p| reused(p, unchanged),
    );
    (ids, Some(params))
}

/// `sky-background`: the raster pass, or the compute one where the scene asks for it or the
/// device cannot filter the LUT.
fn add_background(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    gb: &Gbuffer,
    hdr: ResourceId,
    ids: &SkyIds,
) {
    let raster = scene.file.sky.background_pass == SkyBackgroundMode::Raster;
    if raster && background::raster_possible(pipes, ids.lut.is_some()) {
        background::add_raster(g, scene, pipes, gb, hdr, ids.params, ids.lut);
    } else {
        let why = if raster {
            "compute: the device cannot filter the LUT's format"
        } else {
            "compute: [sky] background_pass"
        };
        add_compute_background(g, scene, pipes, gb, hdr, ids.params, ids.lut, why);
    }
}

/// `sky-background` as a compute pass over every pixel (covered ones write zero), the LUT
/// filtered by hand: the comparison for the raster pass.
#[allow(clippy::too_many_arguments)]
fn add_compute_background(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    gb: &Gbuffer,
    hdr: ResourceId,
    params: ResourceId,
    lut: Option<ResourceId>,
    why: &str,
) {
    let view = ViewConstants::new(scene);
    let mut bindings =
        vec![(gb.view_depth, Access::ComputeRead), (hdr, Access::ComputeWrite), (params, Access::ComputeUniform)];
    if let Some(lut) = lut {
        bindings.push((lut, Access::ComputeRead));
    }
    compute_pass::add_with(
        g,
        "sky-background",
        Effect::Sky,
        pipes.and_then(|p| match lut {
            Some(_) => p.compute("sky-background-lut", shaders::SKY_BACKGROUND_LUT_COMP),
            None => p.compute("sky-background", shaders::SKY_BACKGROUND_COMP),
        }),
        &bindings,
        view,
        Dispatch::Grid(view.size[0], view.size[1]),
        |p| p.note(why),
    );
}

/// `src/renderer/sky/sh.comp` runs one workgroup of this many invocations.
pub const SH_THREADS: u32 = 128;
