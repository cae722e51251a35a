//! An AR frame's composition, wherever it runs: on the GPU, read back (headless) or drawn into
//! the window's image (nothing read back); or on the CPU, both renderings read back and
//! composed by `ar::composite`, the twin, for comparison.

use std::collections::BTreeMap;
use std::time::Instant;

use crate::ar::composite::{composite_frame, PixelKind};
use crate::ar::pose::Pose;
use crate::ar::source::Frame;
use crate::cli::ar::run::{ms_since, note_passes, ArSession, StageTimes};
use crate::cli::ar::Composition;
use crate::profile::{Profiler, Track};
use crate::renderer::ar;
use crate::renderer::ar::executor::{Acquire, WindowFrame};
use crate::renderer::ar::frame::{CameraFrame, CameraLens};
use crate::renderer::ar::view::camera_from_pose;
use crate::scene;

/// A frame's 8-bit sRGB pixels, row by row, as they came: the camera's and the CPU
/// composition's RGB, the GPU composition's RGBA (each consumer converts only if it must); or
/// none on the host, where the GPU composed the frame into the window's image.
#[derive(Debug, Clone)]
pub(in crate::cli) enum Pixels {
    Rgb(Vec<u8>),
    Rgba(Vec<u8>),
    /// In the window's image, to be presented (`shown` false: the window gave no image, so
    /// nothing was drawn). `screenshot`: the image's bytes read back as shown, in its
    /// format's byte order (`Presenter::screenshot_of` makes them RGB).
    // Read by the window alone; a headless build still names the variant (it never makes one).
    #[cfg_attr(not(feature = "window"), allow(dead_code))]
    Window {
        shown: bool,
        screenshot: Option<Vec<u8>>,
    },
}

impl Pixels {
    /// The frame's RGB (none for a frame that lives in the window's image).
    pub fn rgb(&self) -> std::borrow::Cow<'_, [u8]> {
        match self {
            Pixels::Rgb(rgb) => rgb.into(),
            Pixels::Rgba(rgba) => rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect::<Vec<u8>>().into(),
            Pixels::Window { .. } => Vec::new().into(),
        }
    }

    #[cfg(feature = "window")]
    pub fn rgba(&self) -> std::borrow::Cow<'_, [u8]> {
        match self {
            Pixels::Rgb(rgb) => rgb.chunks_exact(3).flat_map(|p| [p[0], p[1], p[2], 255]).collect::<Vec<u8>>().into(),
            Pixels::Rgba(rgba) => rgba.into(),
            Pixels::Window { .. } => Vec::new().into(),
        }
    }
}

/// What a frame's composition reports, wherever it ran.
#[derive(Debug, Clone, Copy)]
pub(in crate::cli) struct CompositionSummary {
    pub composition: Composition,
    /// None for a window frame: its exposure and counts stay on the GPU.
    pub measured: Option<CompositionMeasures>,
}

#[derive(Debug, Clone, Copy)]
pub(in crate::cli) struct CompositionMeasures {
    /// The exposure the virtual objects were drawn with, and whether this frame's ground
    /// estimated it.
    pub exposure: f32,
    pub exposure_estimated: bool,
    pub real_pixels: usize,
    pub virtual_pixels: usize,
}

/// The window a frame may be composed into: what the frame draws besides the composition,
/// and how it gets the window's image.
pub(in crate::cli) struct WindowTarget<'a> {
    pub frame: WindowFrame,
    pub acquire: Acquire<'a>,
}

impl ArSession {
    #[cfg(feature = "window")]
    /// Whether frames are composed on the GPU (so a window frame never reaches the host).
    pub fn composes_on_gpu(&self) -> bool {
        self.composition == Composition::Gpu
    }

    #[cfg(feature = "window")]
    /// Keeps the overlay's atlas on the device, for window frames composed on the GPU.
    pub fn keep_overlay_atlas(&mut self, atlas: &crate::overlay::GlyphAtlas) -> Result<(), String> {
        Ok(self.renderer.keep_overlay_atlas(atlas)?)
    }

    #[cfg(feature = "window")]
    /// Composes `f` again (a paused window shows its frame anew: on the GPU path it lives in
    /// no host image). A frame without a pose keeps the camera's pixels.
    pub fn recompose(
        &mut self,
        f: &mut crate::cli::ar::run::ArFrame,
        window: Option<WindowTarget>,
    ) -> Result<(), String> {
        let Some(pose) = f.tracked else {
            if matches!(f.pixels, Pixels::Window { .. }) {
                // Drawn again from the camera frame, still as it came (the GPU path keeps its lens).
                f.pixels = self.camera_only(&f.frame, false, window)?;
            }
            return Ok(());
        };
        let (mut times, mut passes) = (StageTimes::default(), BTreeMap::new());
        let (pixels, summary) = self.composite(&f.frame, &pose, &mut times, &mut passes, window)?;
        (f.pixels, f.composited) = (pixels, Some(summary));
        (f.times.render, f.times.render_gpu, f.times.composition) = (times.render, times.render_gpu, times.composition);
        f.passes = passes;
        Ok(())
    }

    /// A frame without a pose: the camera's pixels as they are. Drawn into the window's image
    /// by the GPU (its lens taken out there) where `window` is given and frames compose on the
    /// GPU; else the host's copy, its lens taken out here where `still_distorted`.
    pub(super) fn camera_only(
        &mut self,
        frame: &Frame,
        still_distorted: bool,
        window: Option<WindowTarget>,
    ) -> Result<Pixels, String> {
        if let (Some(w), Composition::Gpu) = (window, self.composition) {
            let lens = (!self.lens.is_none()).then_some(CameraLens { distortion: self.lens, k: self.k });
            let input = CameraFrame { rgb: &frame.rgb, exposure: self.exposure_mode, lens };
            let (screenshot, size) = (w.frame.screenshot, (frame.width as u32, frame.height as u32));
            let mut profile = Profiler::default();
            let images = self.renderer.present_camera_only(size, input, w.frame, w.acquire, &mut profile)?;
            let shot = images.as_ref().filter(|_| screenshot).and_then(|i| i.presented.clone());
            return Ok(Pixels::Window { shown: images.is_some(), screenshot: shot });
        }
        Ok(Pixels::Rgb(if still_distorted {
            self.lens.undistort_image(&frame.rgb, frame.width, frame.height, &self.k)
        } else {
            frame.rgb.clone()
        }))
    }

    /// Renders the scene with and without its virtual objects from `pose` and composites the
    /// frame, on the GPU or on the CPU; the renderings' GPU passes go into
    /// `passes` as `with/NAME` and `without/NAME` (and the GPU composition's as
    /// `composition/NAME`).
    pub(super) fn composite(
        &mut self,
        frame: &Frame,
        pose: &Pose,
        times: &mut StageTimes,
        passes: &mut BTreeMap<String, f64>,
        window: Option<WindowTarget>,
    ) -> Result<(Pixels, CompositionSummary), String> {
        let camera = camera_from_pose(pose, &self.k, self.to_scene, frame.width as u32, frame.height as u32);
        let t = Instant::now();
        let mut profile = Profiler::default();
        let r = &mut self.renderer;
        if self.composition == Composition::Gpu {
            let lens = (!self.lens.is_none()).then_some(CameraLens { distortion: self.lens, k: self.k });
            let input = CameraFrame { rgb: &frame.rgb, exposure: self.exposure_mode, lens };
            if let Some(w) = window {
                // Submitted, not waited on: the GPU times are those of the frame that retired
                // to free this one's context, two frames back.
                let screenshot = w.frame.screenshot;
                let images = r.present_composited(camera, input, w.frame, w.acquire, &mut profile)?;
                times.render = ms_since(t);
                note_passes(&profile, "with", times, passes);
                let shot = images.as_ref().filter(|_| screenshot).and_then(|i| i.presented.clone());
                let pixels = Pixels::Window { shown: images.is_some(), screenshot: shot };
                return Ok((pixels, CompositionSummary { composition: Composition::Gpu, measured: None }));
            }
            let images = r.render_composited(camera, input, false, &mut profile)?;
            times.render = ms_since(t);
            note_passes(&profile, "with", times, passes);
            let t = Instant::now();
            let c = images.composition.ok_or("the GPU composition read nothing back")?;
            // The host's share of the composition: taking the composited image out of its
            // readback (the frame's only readback of any size) and into the frame.
            let readback: u64 = profile
                .spans
                .iter()
                .filter(|s| s.track == Track::Cpu && s.name == "readback")
                .map(|s| s.duration_ns)
                .sum();
            times.composition = ms_since(t) + readback as f64 * 1e-6;
            let measured = CompositionMeasures {
                exposure: c.exposure(),
                exposure_estimated: c.state.estimated == 1,
                real_pixels: c.state.real_pixels as usize,
                virtual_pixels: c.state.object_pixels as usize,
            };
            let summary = CompositionSummary { composition: Composition::Gpu, measured: Some(measured) };
            return Ok((Pixels::Rgba(c.rgba), summary));
        }
        let mut without_profile = Profiler::default();
        let with = r.with.render(camera, &[scene::Aov::Depth], &mut profile)?;
        let without = r.without.render(camera, &[scene::Aov::Depth], &mut without_profile)?;
        times.render = ms_since(t);
        note_passes(&profile, "with", times, passes);
        note_passes(&without_profile, "without", times, passes);
        let t = Instant::now();
        let renderings = ar::Renderings { with, without };
        let (with, without) = renderings.views()?;
        let out = composite_frame(&frame.rgb, with, without, self.exposure_mode)?;
        times.composition = ms_since(t);
        let count = |k: PixelKind| out.kinds.iter().filter(|&&x| x == k).count();
        let measured = CompositionMeasures {
            exposure: out.exposure,
            exposure_estimated: out.exposure_estimated,
            real_pixels: count(PixelKind::Real),
            virtual_pixels: count(PixelKind::Object),
        };
        Ok((Pixels::Rgb(out.rgb), CompositionSummary { composition: Composition::Cpu, measured: Some(measured) }))
    }
}
