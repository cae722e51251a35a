//! Image comparisons the sky-light tests share.

use daylit::renderer::frame::images::FrameImages;
use daylit::scene::Aov;

pub fn luminance(p: &[f32; 4]) -> f64 {
    (0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]) as f64
}

/// Mean per-pixel relative error of the HDR luminance over the pixels where `truth` sees a
/// surface (its depth AOV).
pub fn relative_error(image: &FrameImages, truth: &FrameImages) -> f64 {
    let depth = &truth.aovs[&Aov::Depth];
    let pixels: Vec<usize> = (0..depth.len()).filter(|&i| depth[i] > 0.0).collect();
    pixels
        .iter()
        .map(|&i| {
            let t = luminance(&truth.hdr[i]);
            (luminance(&image.hdr[i]) - t).abs() / t.max(1e-6)
        })
        .sum::<f64>()
        / pixels.len().max(1) as f64
}
