//! `daylit bench sky`: each sky model's GPU and CPU time for a full-frame sky, and how far its
//! relative luminance is from the CIE standard clear skies (types 11-13, ISO 15469).

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use glam::DVec3;
use rayon::prelude::*;

use crate::camera::Camera;
use crate::cli::bench::sky_share;
use crate::cli::render;
use crate::cli::render::{load_scene, open_gpu};
use crate::cli::report;
use crate::cli::{scene_path, DeviceArgs};
use crate::interrupt;
use crate::profile::{summarise, Profiler, Track};
use crate::scene;
use crate::scene::description::CameraDesc;
use crate::scene::Scene;
use crate::sky::cie;
use crate::sky::colour::luminance;
use crate::sky::lut;
use crate::sky::model::{Sky, SkyModel, SkySettings};
use crate::sun;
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
    let overrides = render::SceneOverrides {
        width: Some(args.width),
        height: Some(args.height),
        shadows: Some(scene::ShadowTechnique::None),
        sky_light: None,
        sky_lut: None,
    };
    let mut scene = load_scene(&scene_path(None), &overrides)?;
    let base_scene = scene.clone();
    // Look straight up from far away from the objects: every pixel is sky.
    let desc = CameraDesc {
        position: [0.0, 1.7, 80.0],
        target: [0.0, 100.0, 80.001],
        vfov_deg: 50.0,
        intrinsics: None,
        near_m: Some(0.05),
        gltf_camera: None,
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
            render::check_validation(&instance)?;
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
            if interrupt::requested() {
                return Err(interrupt::MESSAGE.into());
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
    lut_section(&args, &scene, &mut md, &mut csv)?;
    if !args.no_gpu {
        sky_share::share_section(&args.device, args.frames, &base_scene, &mut md, &mut csv)?;
    }
    report::write_report(&args.output, "bench_sky", &csv, &md)
}

/// LUT sizes `bench sky` compares (the default among them).
const LUT_SIZES: [[u32; 2]; 4] = [[64, 32], [128, 64], lut::DEFAULT_SIZE, [512, 256]];

/// GPU ms per frame (median) of `sky-lut` and `sky-background` over frames whose sun moves
/// by a hundredth of a degree each, so that every frame rebuilds the LUT.
fn lut_gpu_ms(args: &BenchSkyArgs, scene: &Scene) -> Result<(f64, f64), String> {
    let (instance, mut renderer) = open_gpu(&args.device, scene)?;
    renderer.reuse_unchanged_frames = false;
    let mut profiler = Profiler::default();
    let mut s = scene.clone();
    let sun = scene.lighting.sun;
    let mut result = Ok(());
    for k in 0..=args.frames {
        s.set_sun(sun::SunPosition::from_elevation_azimuth(sun.elevation_deg(), sun.azimuth_deg + 0.01 * k as f64));
        // Frame 0 warms up (the driver compiles the pipelines on first use).
        let mut p = Profiler::default();
        result = renderer.render(&s, &[], 1, if k == 0 { &mut p } else { &mut profiler }).map(|_| ());
        if result.is_err() {
            break;
        }
    }
    drop(renderer);
    render::check_validation(&instance)?;
    result.map_err(|e| e.to_string())?;
    let durations = profiler.durations_ms();
    let ms = |name: &str| durations.get(&(Track::Gpu, name.to_string())).map_or(0.0, |v| summarise(v).median);
    Ok((ms("sky-lut"), ms("sky-background")))
}

/// Per model and LUT size: the LUT's build time, the background pass's time against direct
/// evaluation, and the sampled sky's error against direct evaluation.
fn lut_section(args: &BenchSkyArgs, base: &Scene, md: &mut String, csv: &mut String) -> Result<(), String> {
    use crate::scene::description::SkyLutMode;
    writeln!(md, "\n## Sky-view LUT\n\n{}x{} sky-only frames; GPU ms: median of {} frames, each with the sun moved by 0.01° so the LUT is rebuilt. Error: relative luminance of the LUT's sky against direct evaluation (CPU twin) at 20,000 views over the upper hemisphere: all, near the horizon (elevation under 10°) and around the sun (within 10°).\n\n| model | LUT | build ms | background ms | background speed-up | RMS | worst | horizon RMS | horizon worst | sun RMS | sun worst |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|", args.width, args.height, args.frames).unwrap();
    csv.push_str("\nmodel,lut,build_ms,background_ms,speed_up,rms,worst,horizon_rms,horizon_worst,sun_rms,sun_worst\n");
    for model in [SkyModel::Preetham, SkyModel::Hosek] {
        let mut scene = base.clone();
        scene.file.sky.model = model;
        scene.file.sky.lut = SkyLutMode::Off;
        scene.relight();
        let direct_ms = if args.no_gpu { f64::NAN } else { lut_gpu_ms(args, &scene)?.1 };
        writeln!(md, "| {} | off | - | {direct_ms:.2} | 1.00x | - | - | - | - | - | - |", model.name()).unwrap();
        writeln!(csv, "{},off,,{direct_ms},1,,,,,,", model.name()).unwrap();
        for size in LUT_SIZES {
            scene.file.sky.lut = SkyLutMode::On;
            scene.file.sky.lut_size = size;
            scene.relight();
            let (build, background) = if args.no_gpu { (f64::NAN, f64::NAN) } else { lut_gpu_ms(args, &scene)? };
            let lut = scene.lighting.sky_lut.clone().ok_or("the LUT is on")?;
            let e = lut::error(&lut, &scene.lighting.sky, 20_000);
            let label = format!("{}x{}{}", size[0], size[1], if size == lut::DEFAULT_SIZE { " (default)" } else { "" });
            writeln!(
                md,
                "| {} | {label} | {build:.2} | {background:.2} | {:.2}x | {:.3}% | {:.3}% | {:.3}% | {:.3}% | {:.3}% | {:.3}% |",
                model.name(),
                direct_ms / background.max(1e-9),
                100.0 * e.rms,
                100.0 * e.worst,
                100.0 * e.horizon_rms,
                100.0 * e.horizon_worst,
                100.0 * e.sun_rms,
                100.0 * e.sun_worst
            )
            .unwrap();
            writeln!(
                csv,
                "{},{}x{},{build},{background},{},{},{},{},{},{},{}",
                model.name(),
                size[0],
                size[1],
                direct_ms / background.max(1e-9),
                e.rms,
                e.worst,
                e.horizon_rms,
                e.horizon_worst,
                e.sun_rms,
                e.sun_worst
            )
            .unwrap();
        }
    }
    Ok(())
}
