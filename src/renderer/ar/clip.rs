//! daylit's own AR clip, drawn by the GPU renderer: the scene's ground with the "real"
//! objects of `[[ar.test_object]]` (and their real shadows, from the scene's shadow technique)
//! under the scene's sun and sky, the tag board printed on the ground, seen by a linear camera
//! at a fixed exposure.
//!
//! The renderer has no textures, so the board is printed after the fact: on every ground
//! pixel (where the rendered depth is the ground plane's) the radiance is scaled by the print's
//! albedo over the ground's, sampled 2×2 a pixel. Light is smooth across the ground, so this is
//! the radiance a printed board would have, shadows included.

use std::sync::Arc;

use glam::{DMat3, DVec2, Vec3};

use crate::ar::pose::{Intrinsics, Pose};
use crate::ar::source::ClipRenderer;
use crate::ar::tags::Board;
use crate::ar::ArError;
use crate::gpu::Device;
use crate::profile::Profiler;
use crate::renderer::ar::view;
use crate::renderer::ar::view::{camera_from_pose, ground_point, to_marker_plane};
use crate::renderer::ar::ArRenderError;
use crate::renderer::ar::{with_objects, RenderedScene};
use crate::renderer::frame::images::FrameImages;
use crate::scene::{Aov, Scene};
use crate::shading::srgb_encode;
use crate::sky::colour;

/// The print's albedo: paper white and ink black.
const PAPER: f64 = 0.85;
const INK: f64 = 0.04;

pub struct TestClip {
    pub rendered: RenderedScene,
    board: Board,
    to_scene: DMat3,
    /// Scene radiance to the camera's linear value.
    pub exposure: f32,
    ground_albedo: f64,
    /// The last frame's renderings (the tests read the real shadow from its visibility).
    pub last: Option<FrameImages>,
    pub profiler: Profiler,
}

impl TestClip {
    pub fn new(device: &Arc<Device>, scene: &Scene, board: Board) -> Result<Self, ArRenderError> {
        let ar =
            scene.file.ar.as_ref().ok_or_else(|| ArRenderError::Missing("the test clip needs an [ar] table".into()))?;
        let to_scene = view::marker_to_scene(&ar.marker, scene.file.site.north_heading_deg);
        let clip = with_objects(scene, ar.test_objects.clone())?;
        let ground = scene.file.ground.as_ref().map_or([0.45; 3], |g| g.albedo);
        let ground_albedo = colour::luminance(Vec3::from(ground).as_dvec3()).max(1e-3);
        // The scene's auto exposure puts white ground at 1; the camera keeps headroom below.
        let exposure = 0.8 * clip.lighting.exposure_scale;
        Ok(TestClip {
            rendered: RenderedScene::new(device, clip)?,
            board,
            to_scene,
            exposure,
            ground_albedo,
            last: None,
            profiler: Profiler::default(),
        })
    }

    /// The print's albedo over the ground's at a marker-frame point (1 off the board).
    fn print_factor(&self, p: DVec2) -> f64 {
        let s = self.board.shade(p, -1.0);
        if s < 0.0 {
            1.0
        } else {
            (INK + (PAPER - INK) * s) / self.ground_albedo
        }
    }
}

impl ClipRenderer for TestClip {
    fn render(&mut self, k: &Intrinsics, truth: &Pose, width: usize, height: usize) -> Result<Vec<u8>, ArError> {
        let camera = camera_from_pose(truth, k, self.to_scene, width as u32, height as u32);
        let frame = self.rendered.render(camera, &[Aov::Depth, Aov::Visibility], &mut self.profiler)?;
        let depth =
            frame.aovs.get(&Aov::Depth).ok_or_else(|| ArError::Capture("the clip's rendering has no depth".into()))?;
        let mut rgb = vec![0u8; 3 * width * height];
        for (i, px) in rgb.chunks_exact_mut(3).enumerate() {
            let (x, y) = ((i % width) as f64, (i / width) as f64);
            let centre = ground_point(&camera, x + 0.5, y + 0.5);
            let on_ground = centre.is_some_and(|g| {
                let d = camera.view_depth(g.as_vec3());
                (depth[i] - d).abs() <= 1e-3 * d
            });
            let factor = if on_ground {
                let mut sum = 0.0;
                for (sx, sy) in [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)] {
                    sum += ground_point(&camera, x + sx, y + sy)
                        .map_or(1.0, |g| self.print_factor(to_marker_plane(self.to_scene, g)));
                }
                sum / 4.0
            } else {
                1.0
            };
            let hdr = frame.hdr[i];
            for c in 0..3 {
                let v = hdr[c] as f64 * factor * self.exposure as f64;
                let v = if v.is_finite() { v.clamp(0.0, 1.0) } else { 0.0 };
                px[c] = (srgb_encode(v as f32) * 255.0 + 0.5).floor() as u8;
            }
        }
        self.last = Some(frame);
        Ok(rgb)
    }

    fn describe(&self) -> String {
        format!(
            "a {}-tag board with {} real object(s), drawn by the GPU renderer",
            self.board.tags.len(),
            self.rendered.scene.file.objects.len()
        )
    }
}
