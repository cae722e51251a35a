//! AprilTag detection (tag36h11) through the AprilTag C library (`apriltag` crate): each
//! tag's id, its four corners in pixels in the library's order (counter-clockwise from the
//! tag's bottom left, as `pose::tag_corners` lists them in the marker frame), its centre and
//! the decoder's confidence.

use std::path::Path;

use serde::Serialize;

use crate::ar::ArError;

/// One detected tag.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TagDetection {
    pub family: &'static str,
    pub id: usize,
    /// Pixels (x right, y down; the centre of the top-left pixel is (0.5, 0.5)).
    pub corners: [[f64; 2]; 4],
    pub center: [f64; 2],
    /// Bits the decoder corrected.
    pub hamming: usize,
    /// The decoder's margin: higher is surer.
    pub decision_margin: f32,
}

/// Detector settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectOptions {
    /// Detect on an image this many times smaller (faster; corners are less precise).
    pub decimate: f32,
    /// Gaussian blur sigma before thresholding (0: none).
    pub sigma: f32,
    /// Move the quads' edges onto the strongest gradients.
    pub refine_edges: bool,
    /// Bits the decoder may correct (tag36h11 has a Hamming distance of 11).
    pub max_hamming: usize,
    pub threads: u8,
}

impl Default for DetectOptions {
    fn default() -> Self {
        DetectOptions { decimate: 1.0, sigma: 0.0, refine_edges: true, max_hamming: 1, threads: 1 }
    }
}

/// The tags in an 8-bit grey image, `width` × `height`, rows `stride` bytes apart.
pub fn detect_grey(
    width: usize,
    height: usize,
    stride: usize,
    pixels: &[u8],
    options: &DetectOptions,
) -> Result<Vec<TagDetection>, ArError> {
    if width == 0 || height == 0 || stride < width || pixels.len() < stride * (height - 1) + width {
        return Err(ArError::Image(format!(
            "detect: a {width}x{height} image needs {} bytes, got {}",
            stride * height,
            pixels.len()
        )));
    }
    if width < 8 || height < 8 {
        return Ok(Vec::new());
    }
    if !(options.decimate >= 1.0 && options.decimate.is_finite() && options.sigma >= 0.0 && options.sigma.is_finite()) {
        return Err(ArError::Image(format!(
            "detect: decimate {} must be ≥ 1 and sigma {} ≥ 0",
            options.decimate, options.sigma
        )));
    }
    let mut image =
        apriltag::Image::zeros_with_alignment(width, height, 96).map_err(|e| ArError::Image(format!("detect: {e}")))?;
    let image_stride = image.stride();
    {
        let dst = image.as_slice_mut();
        for y in 0..height {
            dst[y * image_stride..y * image_stride + width].copy_from_slice(&pixels[y * stride..y * stride + width]);
        }
    }
    let mut detector = apriltag::Detector::builder()
        .add_family_bits(apriltag::Family::tag_36h11(), options.max_hamming.min(3))
        .build()
        .map_err(|e| ArError::Image(format!("detect: {e}")))?;
    detector.set_decimation(options.decimate);
    detector.set_sigma(options.sigma);
    detector.set_refine_edges(options.refine_edges);
    detector.set_thread_number(options.threads.max(1));
    let mut found: Vec<TagDetection> = detector
        .detect(&image)
        .into_iter()
        .map(|d| TagDetection {
            family: "tag36h11",
            id: d.id(),
            corners: d.corners(),
            center: d.center(),
            hamming: d.hamming(),
            decision_margin: d.decision_margin(),
        })
        .filter(|d| d.corners.iter().flatten().chain(&d.center).all(|v| v.is_finite()))
        .collect();
    found.sort_by(|a, b| {
        a.id.cmp(&b.id).then(a.center[0].total_cmp(&b.center[0])).then(a.center[1].total_cmp(&b.center[1]))
    });
    Ok(found)
}

/// An image file in any format the `image` crate reads (PNG, JPEG), or an error naming it.
pub fn read_image(path: &Path) -> Result<image::DynamicImage, ArError> {
    let name = path.display();
    image::ImageReader::open(path)
        .map_err(|e| ArError::Image(format!("{name}: {e}")))?
        .with_guessed_format()
        .map_err(|e| ArError::Image(format!("{name}: {e}")))?
        .decode()
        .map_err(|e| ArError::Image(format!("{name}: not an image daylit can read ({e})")))
}

/// The tags in an image file.
pub fn detect_file(path: &Path, options: &DetectOptions) -> Result<Vec<TagDetection>, ArError> {
    let image = read_image(path)?.into_luma8();
    let (w, h) = (image.width() as usize, image.height() as usize);
    detect_grey(w, h, w, image.as_raw(), options).map_err(|e| ArError::Image(format!("{}: {e}", path.display())))
}
