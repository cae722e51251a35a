//! Comparing a shadow technique's visibility with the CPU ray-traced truth.

#![allow(dead_code)]

use daylit::cpu::CpuRenderer;
use daylit::profile::Profiler;
use daylit::renderer::frame::images::FrameImages;
use daylit::renderer::shadows::truth::SunSampling;
use daylit::renderer::GpuRenderer;
use daylit::scene::{Aov, Scene};

pub use daylit::metrics::{agreement, Agreement};

/// Renders `scene` on the GPU (under full validation, checked) and the CPU twin's truth.
pub fn render_with_truth(scene: &Scene, sun: SunSampling) -> (FrameImages, FrameImages) {
    let aovs = [Aov::Visibility, Aov::Depth];
    let (instance, device) = super::gpu();
    let gpu = {
        let mut r = GpuRenderer::new(device, scene).unwrap_or_else(|e| panic!("renderer: {e}"));
        r.render(scene, &aovs, 1, &mut Profiler::default()).unwrap_or_else(|e| panic!("render: {e}"))
    };
    super::assert_no_validation_messages(&instance);
    let cpu = CpuRenderer::new(scene).render_with(scene, &aovs, sun, &mut Profiler::default());
    for f in [&gpu, &cpu] {
        assert!(f.find_non_finite().is_none(), "non-finite value in {:?}", f.find_non_finite());
    }
    (gpu, cpu)
}

/// The rule for exact techniques: at least `min_fraction` of pixels agree and every
/// disagreeing pixel lies within one pixel of a visibility change in the truth. Returns the
/// agreement for reporting.
pub fn assert_matches_truth(name: &str, gpu: &FrameImages, cpu: &FrameImages, min_fraction: f64) -> Agreement {
    let a = agreement(&gpu.aovs[&Aov::Visibility], &cpu.aovs[&Aov::Visibility], gpu.width, gpu.height);
    dump(name, gpu, cpu);
    eprintln!(
        "{name}: {:.4}% agree, {} of {} pixels disagree ({} away from a truth edge), {} shadowed in the truth",
        100.0 * a.fraction(),
        a.disagreeing,
        a.pixels,
        a.away_from_edges,
        a.shadowed
    );
    assert!(a.fraction() >= min_fraction, "{name}: only {:.4}% of pixels agree", 100.0 * a.fraction());
    assert_eq!(a.away_from_edges, 0, "{name}: {} disagreeing pixels lie away from any shadow edge", a.away_from_edges);
    a
}

/// With `DAYLIT_TEST_DUMP=DIR`, writes the visibility of both backends side by side as a PNG
/// (left: technique, red or blue where it disagrees; middle: truth; right: the truth's image).
pub fn dump(name: &str, technique: &FrameImages, truth: &FrameImages) {
    let Some(dir) = std::env::var_os("DAYLIT_TEST_DUMP") else { return };
    let (w, h) = (technique.width, technique.height);
    let (a, b) = (&technique.aovs[&Aov::Visibility], &truth.aovs[&Aov::Visibility]);
    let mut img = image::RgbImage::new(3 * w, h);
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let g = |v: f32| (v.clamp(0.0, 1.0) * 200.0) as u8 + 30;
            // Red: the technique lights what the truth shadows; blue: the other way round.
            let colour = match (a[i] >= 0.5, b[i] >= 0.5) {
                (true, false) => image::Rgb([255, 0, 0]),
                (false, true) => image::Rgb([0, 80, 255]),
                _ => image::Rgb([g(a[i]); 3]),
            };
            img.put_pixel(x, y, colour);
            img.put_pixel(w + x, y, image::Rgb([g(b[i]); 3]));
            let c = truth.ldr[i];
            img.put_pixel(2 * w + x, y, image::Rgb([c[0], c[1], c[2]]));
        }
    }
    let path = std::path::Path::new(&dir).join(format!("{}.png", name.replace(|c: char| !c.is_alphanumeric(), "_")));
    let _ = img.save(path);
}
