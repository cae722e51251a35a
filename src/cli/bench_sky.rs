//! `daylit bench sky`: each sky model's GPU and CPU time for a full-frame sky, and how far its
//! relative luminance is from the CIE standard clear skies (types 11-13, ISO 15469).

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use glam::DVec3;
use rayon::prelude::*;

use super::render::{load_scene, open_gpu};
use super::{scene_path, DeviceArgs};
use crate::profile::{summarise, Profiler, Track};
use crate::scene::camera::Camera;
use crate::scene::description::CameraDesc;
use crate::sky::cie;
use crate::sky::colour::luminance;
use crate::sky::model::{Sky, SkyModel, SkySettings};
use crate::sun::{enu, SunPosition};

#[derive(Debug, clap::Args)]
pub struct BenchSkyArgs {
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub frames: u32,
    #[arg(long, default_value_t = 1280, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub width: u32,
    #[arg(long, default_value_t = 720, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub height: u32,
    #[command(flatten)]
    pub device: DeviceArgs,
    /// Skip the GPU timing (CPU and CIE figures only).
    #[arg(long)]
    pub no_gpu: bool,
    #[arg(long, default_value = "out/bench")]
    pub output: PathBuf,
}

const MODELS: [SkyModel; 3] = [SkyModel::Preetham, SkyModel::PreethamReferenceCode, SkyModel::Hosek];
const SUN_ELEVATIONS: [f64; 5] = [15.0, 30.0, 45.0, 60.0, 75.0];

/// RMS relative deviation of the model's L/Lz from CIE type `t` over views up to 85° from the
/// zenith, at the turbidity in 2..10 that fits best; returns (RMS, best T).
fn cie_fit(model: SkyModel, sky_type: u32, sun_elevation: f64) -> (f64, f64) {
    let p = cie::parameters(sky_type).unwrap();
    let sun = SunPosition::from_elevation_azimuth(sun_elevation, 180.0);
    let zs = (90.0 - sun_elevation).to_radians();
    let mut best = (f64::INFINITY, 0.0);
    let mut t = 2.0;
    while t <= 10.0 + 1e-9 {
        let sky = Sky::new(SkySettings { model, turbidity: t, ground_albedo: 0.3, constant: DVec3::ONE }, &sun);
        let lz = luminance(sky.radiance(DVec3::Z));
        let s = sky.sun_true;
        let (mut sq, mut n) = (0.0, 0);
        for z in (0..=85).step_by(5) {
            for a in (0..360).step_by(15) {
                let v = enu(90.0 - z as f64, a as f64);
                let chi = v.dot(s).clamp(-1.0, 1.0).acos();
                let want = cie::relative_luminance(p, (z as f64).to_radians(), chi, zs);
                let got = luminance(sky.radiance(v)) / lz;
                sq += ((got - want) / want).powi(2);
                n += 1;
            }
        }
        let rms = (sq / n as f64).sqrt();
        if rms < best.0 {
            best = (rms, t);
        }
        t += 0.25;
    }
    best
}

pub fn run(args: BenchSkyArgs) -> Result<(), String> {
    let overrides = super::render::SceneOverrides {
        width: Some(args.width),
        height: Some(args.height),
        shadows: Some(crate::scene::ShadowTechnique::None),
        sky_light: None,
    };
    let mut scene = load_scene(&scene_path(None), &overrides)?;
    // Look straight up from far away from the objects: every pixel is sky.
    let desc = CameraDesc {
        position: [0.0, 1.7, 80.0],
        target: [0.0, 100.0, 80.001],
        vfov_deg: 50.0,
        intrinsics: None,
        near_m: Some(0.05),
    };
    scene.camera = Camera::from_desc(&desc, args.width, args.height)?;
    let mut md = format!(
        "# daylit bench sky\n\nFull-frame sky at {}x{}, median of {} frames. CIE: RMS relative deviation of L/Lz from the CIE clear skies over views 0-85° from the zenith, at the best-fitting turbidity (2..10) for each sun elevation ({:?} deg); mean over the elevations, with the range of fitted T.\n\n| model | GPU ms | CPU ms | CIE 11 RMS (T) | CIE 12 RMS (T) | CIE 13 RMS (T) |\n|---|---:|---:|---:|---:|---:|\n",
        args.width, args.height, args.frames, SUN_ELEVATIONS
    );
    let mut csv = String::from("model,gpu_ms,cpu_ms,cie11_rms,cie12_rms,cie13_rms\n");
    let mut device_name = String::from("-");
    for model in MODELS {
        scene.file.sky.model = model;
        scene.set_sun(scene.lighting.sun);
        let gpu_ms = if args.no_gpu {
            f64::NAN
        } else {
            let (instance, mut renderer) = open_gpu(&args.device, &scene)?;
            // Every frame is timed: each runs every pass.
            renderer.reuse_unchanged_frames = false;
            device_name = renderer.device.info.name.clone();
            let mut profiler = Profiler::default();
            let rendered = renderer
                .render(&scene, &[], 1, &mut Profiler::default())
                .and_then(|_| renderer.render(&scene, &[], args.frames, &mut profiler));
            drop(renderer);
            super::render::check_validation(&instance)?;
            rendered.map_err(|e| e.to_string())?;
            let times: Vec<f64> = profiler
                .spans
                .iter()
                .filter(|s| s.track == Track::Gpu && s.name == "sky-background")
                .map(|s| s.duration_ns as f64 * 1e-6)
                .collect();
            summarise(&times).median
        };
        let sky = scene.lighting.sky;
        let l = scene.lighting.clone();
        let cam = scene.camera;
        let mut cpu = Vec::new();
        for _ in 0..args.frames {
            if crate::interrupt::requested() {
                return Err(crate::interrupt::MESSAGE.into());
            }
            let t = Instant::now();
            let px: Vec<DVec3> = (0..cam.width * cam.height)
                .into_par_iter()
                .map(|i| {
                    let v = l.scene_to_enu(cam.primary_ray(i % cam.width, i / cam.width));
                    sky.radiance(v) + sky.sun_disc(v)
                })
                .collect();
            std::hint::black_box(px);
            cpu.push(t.elapsed().as_secs_f64() * 1e3);
        }
        let cpu_ms = summarise(&cpu).median;
        let mut cells = Vec::new();
        let mut values = Vec::new();
        for t in [11, 12, 13] {
            let fits: Vec<(f64, f64)> = SUN_ELEVATIONS.iter().map(|&e| cie_fit(model, t, e)).collect();
            let mean = fits.iter().map(|f| f.0).sum::<f64>() / fits.len() as f64;
            let (lo, hi) = fits.iter().fold((f64::MAX, f64::MIN), |(a, b), f| (a.min(f.1), b.max(f.1)));
            cells.push(format!("{:.1}% ({lo}-{hi})", mean * 100.0));
            values.push(mean);
        }
        writeln!(md, "| {} | {gpu_ms:.2} | {cpu_ms:.2} | {} | {} | {} |", model.name(), cells[0], cells[1], cells[2])
            .unwrap();
        writeln!(csv, "{},{gpu_ms},{cpu_ms},{},{},{}", model.name(), values[0], values[1], values[2]).unwrap();
    }
    writeln!(
        md,
        "\nGPU device: {device_name}. CPU: the CPU twin's sky evaluation (rayon, {} threads).",
        rayon::current_num_threads()
    )
    .unwrap();
    super::report::write_report(&args.output, "bench_sky", &csv, &md)
}
