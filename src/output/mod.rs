//! Writes a frame: linear HDR (plus AOV channels) as OpenEXR, tone-mapped sRGB as PNG. Every
//! file daylit writes goes through `atomic`, so none is ever left half-written.

pub mod atomic;

use std::path::Path;

use exr::prelude::{AnyChannel, AnyChannels, Encoding, FlatSamples, Image, Layer, LayerAttributes, WritableImage};

use crate::renderer::frame::images::FrameImages;
use crate::scene;

/// Why an output file was not written; messages name the file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OutputError {
    /// The file system refused (create, write, sync, rename).
    #[error("{0}")]
    Io(String),
    /// The image could not be encoded, or holds values no file should (NaN, Inf).
    #[error("{0}")]
    Encode(String),
    /// The write was stopped (Ctrl-C); the target is untouched.
    #[error("interrupted")]
    Interrupted,
}

impl OutputError {
    /// The same error, naming the file it was writing.
    pub fn at(self, path: &std::path::Path) -> OutputError {
        match self {
            OutputError::Io(m) => OutputError::Io(format!("{}: {m}", path.display())),
            OutputError::Encode(m) => OutputError::Encode(format!("{}: {m}", path.display())),
            OutputError::Interrupted => OutputError::Interrupted,
        }
    }
}

/// A message built in place by an encoder is an `Encode` error.
impl From<String> for OutputError {
    fn from(message: String) -> OutputError {
        OutputError::Encode(message)
    }
}

crate::message_of!(OutputError);

/// Refuses to write an image with NaN or Inf in it: a renderer that produced one has a bug, and
/// writing it would hide that.
pub fn write_exr(frame: &FrameImages, path: &Path) -> Result<(), OutputError> {
    if let Some((what, x, y)) = frame.find_non_finite() {
        return Err(OutputError::Encode(format!(
            "refusing to write {}: {what} is not finite at pixel ({x}, {y})",
            path.display()
        )));
    }
    let n = (frame.width * frame.height) as usize;
    let plane = |f: &dyn Fn(usize) -> f32| FlatSamples::F32((0..n).map(f).collect());
    let mut channels: Vec<AnyChannel<FlatSamples>> = Vec::new();
    for (c, name) in ["R", "G", "B", "A"].iter().enumerate() {
        channels.push(AnyChannel::new(*name, plane(&|i| frame.hdr[i][c])));
    }
    let suffix = [["Z", "", ""], ["X", "Y", "Z"], ["R", "G", "B"], ["Y", "", ""]];
    for (aov, data) in &frame.aovs {
        let k = aov.channels();
        let names = match aov {
            scene::Aov::Depth => suffix[0],
            scene::Aov::Normal => suffix[1],
            scene::Aov::Albedo | scene::Aov::Indirect => suffix[2],
            scene::Aov::Visibility => suffix[3],
        };
        for (c, s) in names.iter().take(k).enumerate() {
            let name = format!("{}.{}", aov.name(), s);
            channels.push(AnyChannel::new(name.as_str(), plane(&|i| data[i * k + c])));
        }
    }
    write_layer(frame.width, frame.height, channels, path)
}

/// One losslessly compressed layer of `channels`, written atomically.
fn write_layer(
    width: u32,
    height: u32,
    channels: Vec<AnyChannel<FlatSamples>>,
    path: &Path,
) -> Result<(), OutputError> {
    let layer = Layer::new(
        (width as usize, height as usize),
        LayerAttributes::default(),
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(channels.into()),
    );
    atomic::write_with(path, |w| {
        Image::from_layer(layer)
            .write()
            .to_buffered(w)
            .map_err(|e| OutputError::Encode(format!("cannot write EXR: {e}")))
    })
}

pub fn write_png(frame: &FrameImages, path: &Path) -> Result<(), OutputError> {
    let bytes: Vec<u8> = frame.ldr.iter().flat_map(|p| *p).collect();
    let img = image::RgbaImage::from_raw(frame.width, frame.height, bytes)
        .ok_or_else(|| OutputError::Encode(format!("{}: image buffer has the wrong size", path.display())))?;
    atomic::write_with(path, |w| {
        img.write_to(w, image::ImageFormat::Png).map_err(|e| OutputError::Encode(format!("cannot write PNG: {e}")))
    })
}

/// Writes 8-bit sRGB RGB rows as PNG (AR's composited frames).
pub fn write_rgb_png(width: u32, height: u32, rgb: &[u8], path: &Path) -> Result<(), OutputError> {
    let img = image::RgbImage::from_raw(width, height, rgb.to_vec())
        .ok_or_else(|| OutputError::Encode(format!("{}: image buffer has the wrong size", path.display())))?;
    atomic::write_with(path, |w| {
        img.write_to(w, image::ImageFormat::Png).map_err(|e| OutputError::Encode(format!("cannot write PNG: {e}")))
    })
}

/// Writes named float planes (row-major, `width` x `height` each) as one EXR layer; refuses
/// NaN and Inf as `write_exr` does.
pub fn write_exr_planes(width: u32, height: u32, planes: &[(&str, &[f32])], path: &Path) -> Result<(), OutputError> {
    let n = (width * height) as usize;
    let mut channels: Vec<AnyChannel<FlatSamples>> = Vec::new();
    for (name, data) in planes {
        if data.len() != n {
            return Err(OutputError::Encode(format!("{}: plane {name} has the wrong size", path.display())));
        }
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            return Err(OutputError::Encode(format!(
                "refusing to write {}: {name} is not finite at pixel ({}, {})",
                path.display(),
                i as u32 % width,
                i as u32 / width
            )));
        }
        channels.push(AnyChannel::new(*name, FlatSamples::F32(data.to_vec())));
    }
    write_layer(width, height, channels, path)
}
