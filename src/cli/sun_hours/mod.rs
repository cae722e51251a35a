//! `daylit sun-hours`: hours of direct sun on every surface of a scene over a day, a season
//! or a year (`renderer::sun_hours`), written as maps, CSVs and the areas' verdicts
//! (`outputs`).

mod frames;
mod outputs;

use std::path::PathBuf;

use crate::cli::render::{check_validation, load_scene, open_gpu, SceneOverrides};
use crate::cli::{progress, scene_path, Backend, DeviceArgs};
use crate::renderer::sky_light::twin::bvh::Bvh;
use crate::renderer::sky_light::twin::sky_geometry;
use crate::renderer::sun_hours::twin::light::{normal_enu, sample_light};
use crate::renderer::sun_hours::twin::plan::{Occlusion, PlanOverrides, StudyPlan};
use crate::renderer::sun_hours::twin::receivers::{ground_map, StudyReceivers, Wanted};
use crate::renderer::sun_hours::twin::study::Irradiation;
use crate::renderer::sun_hours::twin::study::{self, Exposure, StudyStats};
use crate::renderer::sun_hours::twin::CpuSunVisibility;
use crate::renderer::sun_hours::GpuSunVisibility;
use crate::scene;
use crate::scene::sun_hours_settings::Quantity;
use crate::scene::Scene;

#[derive(Debug, clap::Args)]
pub struct SunHoursArgs {
    /// The scene (default: the bundled default scene).
    pub scene: Option<PathBuf>,
    /// Start: DATE (its midnight) or DATE'T'HH:MM[:SS], in the scene's time zone (UTC without
    /// one); default `[sun_hours] from`, else the scene's day.
    #[arg(long)]
    pub from: Option<String>,
    /// End, as --from; a DATE alone is the end of that day.
    #[arg(long)]
    pub to: Option<String>,
    /// Sun positions this far apart: 30s, 10min, 1h (default 10min).
    #[arg(long)]
    pub step: Option<String>,
    /// Find each receiver's sunrise and shadow crossings to this many seconds (default 1; 0:
    /// the middle of the step).
    #[arg(long)]
    pub refine: Option<f64>,
    /// What blocks the sun (default: the scene's technique): `volumes` (exact rays), `none`
    /// (the horizon and the surface alone), or a frame technique such as `csm`, which also
    /// renders the camera's image frame by frame, beside the exact one, with its error.
    #[arg(long, value_enum)]
    pub shadows: Option<scene::ShadowTechnique>,
    /// `hours`, or `irradiation` too (kWh/m² of direct and diffuse light from the scene's sun
    /// and sky models).
    #[arg(long, value_enum)]
    pub quantity: Option<Quantity>,
    /// Where the files go (default `[sun_hours] output`, else `sun_hours`).
    #[arg(long)]
    pub output: Option<PathBuf>,
    /// The image of hours from the scene's camera (default: the scene's size, at most 640 wide).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=8192))]
    pub width: Option<u32>,
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=8192))]
    pub height: Option<u32>,
    #[arg(long, value_enum, default_value = "gpu")]
    pub backend: Backend,
    #[command(flatten)]
    pub device: DeviceArgs,
}

/// A finished study: its plan, receivers, what each got and what it cost.
pub struct StudyResult {
    pub plan: StudyPlan,
    pub receivers: StudyReceivers,
    pub exposure: Vec<Exposure>,
    pub stats: StudyStats,
    pub backend: Backend,
    /// Whether the exposures hold irradiation.
    pub irradiation: bool,
    /// The camera's image by a frame technique, when the plan asks for one.
    pub frames: Option<frames::FrameHours>,
}

pub fn run(args: SunHoursArgs) -> Result<(), String> {
    let path = scene_path(args.scene.clone());
    let mut scene = load_scene(&path, &SceneOverrides::default())?;
    let (w, h) = (scene.camera.width, scene.camera.height);
    let (w, h) = match (args.width, args.height) {
        (None, None) if w > 640 => (640, (h as f64 * 640.0 / w as f64).round().max(1.0) as u32),
        (None, None) => (w, h),
        (width, height) => (width.unwrap_or(w), height.unwrap_or(h)),
    };
    scene.set_output_size(w, h);
    let overrides = PlanOverrides {
        from: args.from.clone(),
        to: args.to.clone(),
        step: args.step.clone(),
        refine: args.refine,
        shadows: args.shadows,
    };
    let plan = StudyPlan::new(&scene, &overrides).map_err(|e| format!("{}: {e}", path.display()))?;
    if plan.frames.is_some() && args.backend == Backend::Cpu {
        return Err(format!(
            "sun-hours: {} renders frames on the GPU; the CPU twin is exact (--shadows volumes)",
            plan.technique.name()
        ));
    }
    let dir = args
        .output
        .clone()
        .or_else(|| plan.desc.output.as_ref().map(PathBuf::from))
        .unwrap_or_else(|| PathBuf::from("sun_hours"));
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: cannot create: {e}", dir.display()))?;
    let quantity = args.quantity.or(plan.desc.quantity).unwrap_or(Quantity::Hours);
    let mut result = run_study(&scene, plan, args.backend, &args.device, quantity)?;
    if let Some(technique) = result.plan.frames {
        result.frames = Some(frames::render(&scene, &result, technique, &args.device)?);
    }
    outputs::write_all(&scene, &result, &dir)?;
    Ok(())
}

/// Runs the study on `backend` with a progress bar.
pub fn run_study(
    scene: &Scene,
    plan: StudyPlan,
    backend: Backend,
    device: &DeviceArgs,
    quantity: Quantity,
) -> Result<StudyResult, String> {
    let receivers = StudyReceivers::build(
        scene,
        &plan.desc.probes,
        ground_map(scene, &plan.desc.ground, &plan.desc.areas),
        Wanted::default(),
    );
    let clock = plan.clock().map_err(|e| e.to_string())?;
    let light = |t: f64| sample_light(&scene.file, &clock, t);
    let irradiation = (quantity == Quantity::Irradiation).then(|| Irradiation {
        light: &light,
        normals: receivers.receivers.iter().map(|r| r.normal()).collect(),
        normals_enu: receivers.receivers.iter().map(|r| normal_enu(r.normal(), plan.north_heading_deg)).collect(),
    });
    let irradiation = irradiation.as_ref();
    eprintln!(
        "sun-hours: {} to {}, {} sun positions {} s apart, refined to {} s; {} receivers",
        plan.from,
        plan.to,
        plan.interval.samples(),
        plan.interval.step_s,
        plan.interval.refine_s,
        receivers.receivers.len()
    );
    let bar = progress::progress(plan.interval.samples() as u64, "sun positions, then crossings");
    let mut report = |done: u64, total: u64| {
        bar.set_length(total);
        bar.set_position(done);
    };
    let empty = Bvh::default();
    let sky = sky_geometry(scene);
    let bvh = match plan.occlusion {
        Occlusion::Exact => &sky.bvh,
        Occlusion::None => &empty,
    };
    // Without occluders there is nothing for the GPU to trace.
    let backend = if plan.occlusion == Occlusion::None { Backend::Cpu } else { backend };
    let (exposure, stats) = match backend {
        Backend::Cpu => {
            let mut vis = CpuSunVisibility { bvh, receivers: &receivers.receivers };
            match study::run_with(&plan.interval, &clock, &mut vis, irradiation, &mut report) {
                Ok(out) => out,
                Err(never) => match never {},
            }
        }
        Backend::Gpu => {
            let (instance, mut renderer) = open_gpu(device, scene)?;
            let out = {
                let mut vis =
                    GpuSunVisibility::new(&mut renderer, scene, &receivers.receivers).map_err(|e| e.to_string())?;
                study::run_with(&plan.interval, &clock, &mut vis, irradiation, &mut report)
                    .map_err(|e| e.to_string())?
            };
            drop(renderer);
            check_validation(&instance)?;
            out
        }
    };
    bar.finish_and_clear();
    let irradiation = irradiation.is_some();
    Ok(StudyResult { plan, receivers, exposure, stats, backend, irradiation, frames: None })
}
