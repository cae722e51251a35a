//! `daylit bench materials`: what textures and alpha cost. A generated scene (textured boxes
//! and alpha-masked foliage cards crossed in pairs, on a ground) is drawn three ways: with
//! plain materials, with its textures but every material opaque, and with textures and alpha
//! masks. Per way, the median GPU time of the G-buffer and shadow-map depth passes, the frame's
//! total, and the texture memory. CSV, JSON and a Markdown table.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Mat4, Vec2, Vec3};

use crate::cli::progress::progress;
use crate::cli::render::{check_validation, open_gpu};
use crate::cli::DeviceArgs;
use crate::interrupt;
use crate::output::atomic;
use crate::profile::{human_bytes, summarise, Profiler, Track};
use crate::scene::geometry::{ground_grid, MeshData, SceneGeometry};
use crate::scene::gltf::GltfError;
use crate::scene::material::{image, AlphaMode, Material, Sampler, Texture, TextureLevel};
use crate::scene::{Aov, Scene};

#[derive(Debug, clap::Args)]
pub struct BenchMaterialsArgs {
    /// Foliage cards (each a crossed pair of quads).
    #[arg(long, default_value_t = 400, value_parser = clap::value_parser!(u32).range(1..=100000))]
    pub cards: u32,
    /// Texels a side of the box and leaf textures.
    #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u32).range(8..=8192))]
    pub texture_size: u32,
    /// GPU frames per way after one warm-up (medians are reported).
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub frames: u32,
    /// The shadow-map technique whose depth pass is timed.
    #[arg(long, default_value = "pcf")]
    pub technique: String,
    #[arg(long, default_value_t = 640, value_parser = clap::value_parser!(u32).range(16..=4096))]
    pub width: u32,
    #[arg(long, default_value_t = 360, value_parser = clap::value_parser!(u32).range(16..=4096))]
    pub height: u32,
    #[command(flatten)]
    pub device: DeviceArgs,
    #[arg(long, default_value = "out/bench")]
    pub output: PathBuf,
}

/// How the scene's materials are drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Way {
    Plain,
    Textured,
    TexturedMasked,
}

impl Way {
    fn name(self) -> &'static str {
        match self {
            Way::Plain => "plain",
            Way::Textured => "textured",
            Way::TexturedMasked => "textured+alpha",
        }
    }
}

#[derive(Debug, Clone, serde::Serialize)]
struct Row {
    way: &'static str,
    gbuffer_ms: f64,
    shadow_depth_ms: f64,
    frame_ms: f64,
    texture_bytes: u64,
}

fn scene_text(technique: &str, width: u32, height: u32) -> String {
    format!(
        r#"
[site]
latitude = 48.14
longitude = 11.58
[time]
utc = "2024-06-21T09:30:00Z"
[shadows]
technique = "{technique}"
max_distance_m = 60.0
[ground]
size_m = 1.0
[camera]
position = [0.0, 6.0, 22.0]
target = [0.0, 1.5, 0.0]
[output]
width = {width}
height = {height}
"#
    )
}

/// A texture of `size` texels a side from `texel(u, v)` (u, v in 0..1), with its mips.
fn texture(name: &str, size: u32, texel: impl Fn(f32, f32) -> [u8; 4] + Sync) -> Arc<Texture> {
    let texels = (0..size * size)
        .map(|i| {
            let (x, y) = (i % size, i / size);
            u32::from_le_bytes(texel((x as f32 + 0.5) / size as f32, (y as f32 + 0.5) / size as f32))
        })
        .collect();
    Arc::new(Texture {
        name: name.into(),
        levels: image::mip_chain(TextureLevel { width: size, height: size, texels }),
    })
}

/// A leaf-like alpha: a lens-shaped blade with a few holes, green.
fn leaf(u: f32, v: f32) -> [u8; 4] {
    let (x, y) = (2.0 * u - 1.0, 2.0 * v - 1.0);
    let blade = x.abs() < 0.9 * (1.0 - y * y).max(0.0).sqrt();
    let hole = ((8.0 * u).fract() - 0.5).hypot((8.0 * v).fract() - 0.5) < 0.18;
    let a = if blade && !hole { 255 } else { 0 };
    [60, (120.0 + 80.0 * v) as u8, 40, a]
}

/// Brick-like stripes.
fn bricks(u: f32, v: f32) -> [u8; 4] {
    let row = (v * 16.0) as u32;
    let shift = if row.is_multiple_of(2) { 0.0 } else { 0.5 };
    let mortar = (v * 16.0).fract() < 0.1 || ((u * 8.0 + shift).fract()) < 0.06;
    if mortar {
        [200, 200, 190, 255]
    } else {
        [150 + (row * 7 % 40) as u8, 60, 40, 255]
    }
}

/// An axis-aligned quad with texture coordinates 0..1, for `material`.
fn quad(mesh: &mut MeshData, corners: [Vec3; 4], material: u32) {
    let base = mesh.positions.len() as u32;
    let n = (corners[1] - corners[0]).cross(corners[3] - corners[0]).normalize_or(Vec3::Y);
    for (p, uv) in corners.into_iter().zip([Vec2::new(0.0, 1.0), Vec2::new(1.0, 1.0), Vec2::new(1.0, 0.0), Vec2::ZERO])
    {
        mesh.positions.push(p);
        mesh.normals.push(n);
        mesh.albedo.push(Vec3::ONE);
        mesh.alpha.push(1.0);
        mesh.uvs.push(uv);
        mesh.material.push(material);
    }
    mesh.indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
}

/// The boxes and the cards, their materials as `way` draws them.
fn geometry(args: &BenchMaterialsArgs, way: Way) -> SceneGeometry {
    let size = args.texture_size;
    let mut mesh = MeshData::default();
    if way != Way::Plain {
        mesh.textures = vec![texture("bricks", size, bricks), texture("leaf", size, leaf)];
        let masked = if way == Way::TexturedMasked { AlphaMode::Mask { cutoff: 0.5 } } else { AlphaMode::Opaque };
        mesh.materials = vec![
            Material { name: "bricks".into(), texture: Some(0), ..Material::plain() },
            Material {
                name: "leaf".into(),
                texture: Some(1),
                sampler: Sampler::default(),
                alpha: masked,
                ..Material::plain()
            },
        ];
    }
    // Four 4 m boxes (walls only) behind the foliage.
    for k in 0..4 {
        let (x0, z0) = (-14.0 + 7.0 * k as f32, -8.0);
        let (x1, z1, h) = (x0 + 4.0, z0 + 4.0, 4.0 + k as f32);
        let c = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
        for [a, b] in [
            [c(x0, 0.0, z1), c(x1, 0.0, z1)],
            [c(x1, 0.0, z1), c(x1, 0.0, z0)],
            [c(x1, 0.0, z0), c(x0, 0.0, z0)],
            [c(x0, 0.0, z0), c(x0, 0.0, z1)],
        ] {
            quad(&mut mesh, [a, b, b + Vec3::Y * h, a + Vec3::Y * h], 0);
        }
    }
    // The cards on a jittered grid in front of them.
    let side = (args.cards as f32).sqrt().ceil() as u32;
    for i in 0..args.cards {
        let (gx, gz) = (i % side, i / side);
        let jitter = ((i.wrapping_mul(2_654_435_761) >> 8) % 1000) as f32 / 1000.0;
        let p = Vec3::new(
            -12.0 + 24.0 * (gx as f32 + jitter) / side as f32,
            0.0,
            -4.0 + 14.0 * (gz as f32 + 0.5) / side as f32,
        );
        let (w, h) = (0.8, 1.6 + jitter);
        for d in [Vec3::X, Vec3::Z] {
            let (a, b) = (p - d * w, p + d * w);
            quad(&mut mesh, [a, b, b + Vec3::Y * h, a + Vec3::Y * h], 1);
        }
    }
    let mut g = SceneGeometry::default();
    let ground = ground_grid(60.0, Vec3::splat(0.3), None, 60.0);
    g.push_object("ground", &ground, Mat4::IDENTITY, false, true);
    g.push_object("scene", &mesh, Mat4::IDENTITY, true, true);
    g
}

fn median_ms(profiler: &Profiler, name: Option<&str>) -> f64 {
    let mut per_frame: std::collections::BTreeMap<u32, f64> = Default::default();
    for s in profiler.spans.iter().filter(|s| s.track == Track::Gpu && name.is_none_or(|n| s.name == n)) {
        *per_frame.entry(s.frame).or_default() += s.duration_ns as f64 * 1e-6;
    }
    summarise(&per_frame.into_values().collect::<Vec<_>>()).median
}

pub fn run(args: BenchMaterialsArgs) -> Result<(), String> {
    let text = scene_text(&args.technique, args.width, args.height);
    let no_files = |p: &Path, _: &crate::scene::gltf::NodeFilter| -> Result<_, GltfError> {
        Err(GltfError::File(format!("{}: the bench scene reads no files", p.display())))
    };
    let base = Scene::from_toml_with(Path::new("bench-materials.toml"), &text, &no_files).map_err(|e| e.to_string())?;
    if !base.file.shadows.technique.uses_map() {
        return Err(format!("--technique {}: give a shadow-map technique (its depth pass is timed)", args.technique));
    }
    let mut rows = Vec::new();
    let mut device = String::from("-");
    let ways = [Way::Plain, Way::Textured, Way::TexturedMasked];
    let bar = progress(ways.len() as u64, "material ways");
    for way in ways {
        if interrupt::requested() {
            return Err(interrupt::MESSAGE.into());
        }
        let mut scene = base.clone();
        scene.set_geometry(geometry(&args, way));
        let (instance, mut renderer) = open_gpu(&args.device, &scene)?;
        renderer.reuse_unchanged_frames = false;
        device = renderer.device.info.name.clone();
        let mut profiler = Profiler::default();
        let result = renderer.render(&scene, &[Aov::Visibility], 1, &mut Profiler::default()).and_then(|_| {
            for _ in 0..args.frames {
                renderer.render(&scene, &[Aov::Visibility], 1, &mut profiler)?;
            }
            Ok(())
        });
        drop(renderer);
        check_validation(&instance)?;
        result.map_err(|e| e.to_string())?;
        rows.push(Row {
            way: way.name(),
            gbuffer_ms: median_ms(&profiler, Some("gbuffer")),
            shadow_depth_ms: median_ms(&profiler, Some("shadow-depth")),
            frame_ms: median_ms(&profiler, None),
            texture_bytes: scene.geometry.materials.texture_bytes(),
        });
        bar.inc(1);
    }
    bar.finish_and_clear();
    write_reports(&args, &device, &rows)
}

fn write_reports(args: &BenchMaterialsArgs, device: &str, rows: &[Row]) -> Result<(), String> {
    let dir = &args.output;
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut csv = String::from("way,gbuffer_ms,shadow_depth_ms,frame_ms,texture_bytes\n");
    for r in rows {
        writeln!(csv, "{},{:.4},{:.4},{:.4},{}", r.way, r.gbuffer_ms, r.shadow_depth_ms, r.frame_ms, r.texture_bytes)
            .unwrap();
    }
    let plain = &rows[0];
    let ratio = |a: f64, b: f64| if b > 0.0 { format!("{:.2}x", a / b) } else { "-".into() };
    let mut md = format!(
        "# Materials: what textures and alpha cost\n\nDevice: {device}. {} foliage cards, {} texture(s) of {}² texels, {} technique, {}x{}, median of {} frames.\n\n| way | gbuffer ms | vs plain | shadow-depth ms | vs plain | frame ms | texture memory |\n|---|---|---|---|---|---|---|\n",
        args.cards, 2, args.texture_size, args.technique, args.width, args.height, args.frames
    );
    for r in rows {
        writeln!(
            md,
            "| {} | {:.3} | {} | {:.3} | {} | {:.3} | {} |",
            r.way,
            r.gbuffer_ms,
            ratio(r.gbuffer_ms, plain.gbuffer_ms),
            r.shadow_depth_ms,
            ratio(r.shadow_depth_ms, plain.shadow_depth_ms),
            r.frame_ms,
            human_bytes(r.texture_bytes)
        )
        .unwrap();
    }
    let json = serde_json::to_string_pretty(&serde_json::json!({ "device": device, "rows": rows })).unwrap();
    for (name, body) in
        [("bench_materials.csv", csv), ("bench_materials.md", md.clone()), ("bench_materials.json", json)]
    {
        let path = dir.join(name);
        atomic::write(&path, body.as_bytes()).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    print!("{md}");
    Ok(())
}
