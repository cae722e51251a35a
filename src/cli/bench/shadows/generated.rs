//! `daylit bench shadows --sweep N --seed S`: every shadow technique on N generated scenes
//! (`scene::random_scene`, seeds S..S+N) against the CPU ray-traced truth. Per technique: the
//! worst, 5th-percentile and median IoU of its shadow against the truth's, the scene that gave
//! the worst (so a regression names its case), and the floor it is held to. Files:
//! `bench_shadows_sweep.{csv,md}`, `bench_shadows_sweep_summary.csv`, and per technique its worst
//! scene's image (`bench_shadows_sweep_worst_<technique>.png`: the technique's visibility with
//! its mistakes in red and blue beside the truth's); `tests/shadows/sweep.rs` runs a fixed seed set.
//!
//! What is counted: the shadowed pixels (visibility below 0.5) of surfaces that face the sun
//! (a face turned away is dark under every technique by the same facing test, and counting it
//! would flatter them all); for projection shadows only the ground's pixels, all they shade.
//! A scene counts for a technique when the truth's shadow and the technique's together cover
//! at least 0.5% of the image (288 pixels at 320×180): below that the IoU measures a handful of
//! edge pixels, where the rasteriser and the ray caster may cover a pixel with different
//! surfaces.

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

use glam::Vec3;

use crate::cli::bench::shadows::BenchShadowsArgs;
use crate::cli::progress::progress;
use crate::cli::render::{check_validation, open_gpu};
use crate::cpu::CpuRenderer;
use crate::interrupt;
use crate::metrics::{shadow_edge_pixels, shadow_iou};
use crate::output::atomic;
use crate::profile::Profiler;
use crate::renderer::frame::images::FrameImages;
use crate::renderer::shadows::truth::{SunSampling, DISC_STRATA};
use crate::renderer::GpuRenderer;
use crate::scene::random_scene::{random_scene_in, Family, RandomScene};
use crate::scene::{Aov, Scene, ShadowTechnique};

/// The IoU each technique is held to over a sweep of `family` (issue 23; the deck family,
/// issue 35); None: reported, not held. On the deck family one map over 5 km has texels of
/// metres where the railing's bars are centimetres: no single map can resolve it (the
/// renderer says so, `shadows::maps::resolution`), so only cascades and volumes are held.
pub fn floor(family: Family, t: ShadowTechnique) -> Option<f64> {
    use ShadowTechnique::*;
    match (family, t) {
        (Family::General, Volumes) => Some(0.99),
        // A line of pixels along a parapet's top seen edge-on splits between its top and its
        // face differently in raster and ray (`tests/shadows/sweep.rs`).
        (Family::Deck, Volumes) => Some(0.97),
        (_, Csm | Hsm) => Some(0.85),
        (Family::General, Pcf) => Some(0.85),
        (Family::General, Ssm | Vsm | Lvsm | Evsm | Msm | Pcss) => Some(0.7),
        (Family::General, Projection) => Some(0.95),
        _ => Option::None,
    }
}

/// One technique on one scene.
struct Outcome {
    seed: u64,
    technique: ShadowTechnique,
    /// None: too little shadow in the scene to count.
    iou: Option<f64>,
    /// The IoU over the same pixels less those on the truth's shadow edges (`off_edges`).
    iou_off_edges: Option<f64>,
    counted_pixels: usize,
}

/// Side by side: the technique's visibility with its mistakes marked (red: lit where the
/// truth is in shadow; blue: shadowed where the truth is lit; dim: not counted), and the
/// truth's.
fn comparison_image(v: &[f32], t: &[f32], mask: &[bool], width: u32, height: u32) -> image::RgbImage {
    let mut img = image::RgbImage::new(2 * width, height);
    let grey = |x: f32, on: bool| image::Rgb([((x.clamp(0.0, 1.0) * 200.0) as u8 + 30) / if on { 1 } else { 3 }; 3]);
    for i in 0..v.len() {
        let (x, y) = (i as u32 % width, i as u32 / width);
        let colour = match (mask[i], v[i] >= 0.5, t[i] >= 0.5) {
            (true, true, false) => image::Rgb([255, 0, 0]),
            (true, false, true) => image::Rgb([0, 80, 255]),
            (on, ..) => grey(v[i], on),
        };
        img.put_pixel(x, y, colour);
        img.put_pixel(width + x, y, grey(t[i], mask[i]));
    }
    img
}

/// Which pixels count for `technique`: surfaces facing the sun, and for projection shadows
/// only the ground (up-facing at height 0).
fn counted(scene: &Scene, truth: &FrameImages, technique: ShadowTechnique) -> Vec<bool> {
    let to_sun = scene.lighting.sun_direction.0;
    let (depth, normal) = (&truth.aovs[&Aov::Depth], &truth.aovs[&Aov::Normal]);
    let c = &scene.camera;
    let ground_only = matches!(technique, ShadowTechnique::Projection | ShadowTechnique::ProjectionSoft);
    (0..depth.len())
        .map(|i| {
            let n = Vec3::from_slice(&normal[3 * i..3 * i + 3]);
            if depth[i] <= 0.0 || n.dot(to_sun) <= 0.02 {
                return false;
            }
            if !ground_only {
                return true;
            }
            let (x, y) = ((i as u32) % truth.width, (i as u32) / truth.width);
            let ray = c.primary_ray(x, y);
            let along = ray.dot(c.forward.as_vec3()).max(1e-6);
            let p = c.position.as_vec3() + ray * (depth[i] / along);
            n.y > 0.999 && p.y.abs() < 0.02 + 1e-4 * depth[i]
        })
        .collect()
}

/// Whether the rasteriser and the ray caster see the same surface in each pixel (their depths
/// agree to 0.1%): where a bar or wire thinner than a pixel is hit by one and missed by the
/// other, the two shade different surfaces, and a shadow there says nothing of the technique.
fn same_surface(raster: &[f32], ray: &[f32]) -> Vec<bool> {
    raster.iter().zip(ray).map(|(&a, &b)| (a - b).abs() <= 1e-3 * b.abs() + 1e-3).collect()
}

fn truth(scene: &Scene, sun: SunSampling) -> FrameImages {
    CpuRenderer::new(scene).render_with(
        scene,
        &[Aov::Visibility, Aov::Depth, Aov::Normal],
        sun,
        &mut Profiler::default(),
    )
}

fn run_scene(
    generated: &RandomScene,
    techniques: &[ShadowTechnique],
    renderer: &mut GpuRenderer,
    warned: &mut Vec<ShadowTechnique>,
    bar: &indicatif::ProgressBar,
) -> Result<Vec<(Outcome, image::RgbImage)>, String> {
    let scene = &generated.scene;
    let point = truth(scene, SunSampling::Point);
    let disc = techniques
        .iter()
        .any(|t| t.soft())
        .then(|| truth(scene, SunSampling::Disc { strata: DISC_STRATA, seed: generated.seed }));
    let min_pixels = ((point.width * point.height) as usize / 200).max(20);
    let mut out = Vec::new();
    for &t in techniques {
        let mut s = scene.clone();
        s.file.shadows.technique = t;
        // Once a technique over the sweep, naming the first scene it cannot resolve.
        bar.suspend(|| crate::cli::render::warn_unresolved(&s, warned));
        let frame = renderer
            .render(&s, &[Aov::Visibility, Aov::Depth], 1, &mut Profiler::default())
            .map_err(|e| format!("{}, {}: {e}", generated.describe(), t.name()))?;
        if let Some((what, x, y)) = frame.find_non_finite() {
            return Err(format!("{}, {}: non-finite {what} at pixel ({x}, {y})", generated.describe(), t.name()));
        }
        let tr = if t.soft() { disc.as_ref().unwrap_or(&point) } else { &point };
        let mask = counted(scene, &point, t);
        let (v, tv) = (&frame.aovs[&Aov::Visibility], &tr.aovs[&Aov::Visibility]);
        let union = (0..v.len()).filter(|&i| mask[i] && (v[i] < 0.5 || tv[i] < 0.5)).count();
        let edges = shadow_edge_pixels(tv, frame.width, frame.height);
        let same = same_surface(&frame.aovs[&Aov::Depth], &point.aovs[&Aov::Depth]);
        let counts = union >= min_pixels;
        let iou = counts.then(|| shadow_iou(v, tv, |i| mask[i])).flatten();
        let iou_off_edges = counts.then(|| shadow_iou(v, tv, |i| mask[i] && !edges[i] && same[i])).flatten();
        let image = comparison_image(v, tv, &mask, frame.width, frame.height);
        out.push((Outcome { seed: generated.seed, technique: t, iou, iou_off_edges, counted_pixels: union }, image));
    }
    Ok(out)
}

/// Worst (with its seed), 5th percentile and median of one IoU over the scenes counted.
#[derive(Debug, Clone, Copy, Default)]
pub struct Stats {
    pub worst: Option<(f64, u64)>,
    pub p5: Option<f64>,
    pub median: Option<f64>,
}

impl Stats {
    fn of(mut v: Vec<(f64, u64)>) -> Stats {
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        let at = |q: f64| (!v.is_empty()).then(|| v[(q * (v.len() - 1) as f64).round() as usize].0);
        Stats { worst: v.first().copied(), p5: at(0.05), median: at(0.5) }
    }
}

/// Per technique: the scenes counted, and the IoU over them off the truth's shadow edges (what
/// the floors hold) and over every counted pixel.
pub struct Summary {
    pub technique: ShadowTechnique,
    pub scenes: usize,
    pub off_edges: Stats,
    pub all_pixels: Stats,
}

fn summarise(outcomes: &[Outcome], techniques: &[ShadowTechnique]) -> Vec<Summary> {
    techniques
        .iter()
        .map(|&t| {
            let mine = || outcomes.iter().filter(move |o| o.technique == t);
            let off: Vec<(f64, u64)> = mine().filter_map(|o| o.iou_off_edges.map(|i| (i, o.seed))).collect();
            let all: Vec<(f64, u64)> = mine().filter_map(|o| o.iou.map(|i| (i, o.seed))).collect();
            Summary { technique: t, scenes: all.len(), off_edges: Stats::of(off), all_pixels: Stats::of(all) }
        })
        .collect()
}

pub fn run(args: &BenchShadowsArgs, count: u32, first_seed: u64) -> Result<(), String> {
    let techniques = if args.techniques.is_empty() { super::sweep::all_techniques() } else { args.techniques.clone() };
    let first = random_scene_in(args.family, first_seed, args.width, args.height).map_err(|e| e.to_string())?;
    let (instance, mut renderer) = open_gpu(&args.device, &first.scene)?;
    let device_name = renderer.device.info.name.clone();
    let (device, pipes) = (renderer.device.clone(), renderer.shared_pipelines());
    let bar = progress(count as u64, "generated scenes");
    let mut outcomes = Vec::new();
    let mut worst = std::collections::BTreeMap::new();
    let mut described = Vec::new();
    let mut warned = Vec::new();
    let mut result = Ok(());
    for k in 0..count as u64 {
        if interrupt::requested() {
            result = Err(interrupt::MESSAGE.to_string());
            break;
        }
        let generated = match k {
            0 => first.clone(),
            _ => random_scene_in(args.family, first_seed + k, args.width, args.height).map_err(|e| e.to_string())?,
        };
        if k > 0 {
            renderer = GpuRenderer::with_pipelines(device.clone(), Arc::clone(&pipes), &generated.scene)
                .map_err(|e| e.to_string())?;
        }
        renderer.reuse_unchanged_frames = false;
        match run_scene(&generated, &techniques, &mut renderer, &mut warned, &bar) {
            Ok(o) => {
                for (outcome, image) in o {
                    // Each technique's worst scene so far, to look at.
                    let iou = outcome.iou_off_edges.unwrap_or(2.0);
                    let slot = worst.entry(outcome.technique.name()).or_insert((2.0, image::RgbImage::new(0, 0)));
                    if iou < slot.0 {
                        *slot = (iou, image);
                    }
                    outcomes.push(outcome);
                }
            }
            Err(e) => {
                result = Err(e);
                break;
            }
        }
        described.push((generated.seed, generated.describe()));
        bar.inc(1);
    }
    bar.finish_and_clear();
    drop(renderer);
    check_validation(&instance)?;
    result?;
    let summaries = summarise(&outcomes, &techniques);
    write(&args.output, args, &device_name, count, first_seed, &outcomes, &summaries, &described)?;
    for (name, (_, image)) in worst.iter().filter(|w| w.1 .0 <= 1.0) {
        let path = args.output.join(format!("bench_shadows_sweep_worst_{name}.png"));
        image.save(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(())
}

fn fmt(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| format!("{x:.3}"))
}

#[allow(clippy::too_many_arguments)]
fn write(
    dir: &Path,
    args: &BenchShadowsArgs,
    device: &str,
    count: u32,
    first_seed: u64,
    outcomes: &[Outcome],
    summaries: &[Summary],
    described: &[(u64, String)],
) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let scene_of = |seed: u64| described.iter().find(|d| d.0 == seed).map_or("", |d| d.1.as_str());
    let mut csv = String::from("seed,technique,iou_off_edges,iou,counted_pixels,scene\n");
    for o in outcomes {
        let f = |v: Option<f64>| v.map_or(String::new(), |i| format!("{i:.5}"));
        let _ = writeln!(
            csv,
            "{},{},{},{},{},\"{}\"",
            o.seed,
            o.technique.name(),
            f(o.iou_off_edges),
            f(o.iou),
            o.counted_pixels,
            scene_of(o.seed)
        );
    }
    let mut md = format!(
        "# daylit bench shadows --sweep {count} --family {} --seed {first_seed}\n\n{}x{}, GPU device: {device}. IoU of each technique's shadow (visibility < 0.5) against the CPU truth's (point sun; a disc sun for pcss and projection-soft), over the sun-facing surfaces' pixels (projection: the ground's), off the truth's shadow edges (pixels whose 3x3 neighbourhood holds both lit and shadow are left out: a one-pixel shift of an edge is no error) and over all of them. A scene counts where the two shadows cover at least 0.5% of the image. The floors hold the worst IoU off edges.\n\n| technique | scenes | worst IoU | 5th percentile | median | worst IoU, edges too | floor | worst scene |\n|---|---:|---:|---:|---:|---:|---:|---|\n",
        args.family.name(),
        args.width,
        args.height
    );
    let mut summary_csv = String::from(
        "technique,scenes,worst_iou,worst_seed,p5_iou,median_iou,worst_iou_all_pixels,p5_iou_all_pixels,floor,meets_floor\n",
    );
    for s in summaries {
        let f = floor(args.family, s.technique);
        let (off, all) = (&s.off_edges, &s.all_pixels);
        let meets = match (f, off.worst) {
            (Some(f), Some((w, _))) => (w >= f).to_string(),
            _ => String::new(),
        };
        let worst_seed = off.worst.map_or(String::new(), |w| w.1.to_string());
        let (name, scenes) = (s.technique.name().to_string(), s.scenes.to_string());
        let figures = [fmt(off.worst.map(|w| w.0)), fmt(off.p5), fmt(off.median), fmt(all.worst.map(|w| w.0))];
        let [worst, p5, median, worst_all] = figures.clone();
        let row = [name.clone(), scenes.clone(), worst, worst_seed, p5, median, worst_all, fmt(all.p5), fmt(f), meets];
        let _ = writeln!(summary_csv, "{}", row.join(","));
        let cells =
            [vec![name, scenes], figures.to_vec(), vec![fmt(f), off.worst.map_or("-", |w| scene_of(w.1)).into()]];
        let _ = writeln!(md, "| {} |", cells.concat().join(" | "));
    }
    for (name, text) in [
        ("bench_shadows_sweep.csv", &csv),
        ("bench_shadows_sweep_summary.csv", &summary_csv),
        ("bench_shadows_sweep.md", &md),
    ] {
        atomic::write(&dir.join(name), text.as_bytes()).map_err(|e| format!("{}: {e}", dir.join(name).display()))?;
    }
    print!("{md}");
    Ok(())
}
