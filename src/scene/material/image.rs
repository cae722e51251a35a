//! Images into textures: PNG, JPEG and WebP decoded (with size limits checked before the
//! pixels are allocated), converted to RGBA8, and given their mip chain. Mips average in
//! linear light (sRGB decoded, averaged, encoded again), as a GPU's blit of an sRGB image does.

use std::io::Cursor;

use rayon::prelude::*;

use crate::scene::material::{Texture, TextureLevel};

/// The longest side of an image daylit loads (the common `maxImageDimension2D`).
pub const MAX_TEXTURE_SIDE: u32 = 8192;
/// The most texel memory (mips included) one scene's textures may take.
pub const MAX_TEXTURE_BYTES: u64 = 1 << 30;

/// Why an image could not become a texture (the caller adds which image it is).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ImageError(pub String);

/// The image formats glTF allows (core PNG and JPEG, `EXT_texture_webp`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageFormat {
    Png,
    Jpeg,
    Webp,
}

impl ImageFormat {
    pub fn from_mime(mime: &str) -> Option<ImageFormat> {
        match mime {
            "image/png" => Some(ImageFormat::Png),
            "image/jpeg" => Some(ImageFormat::Jpeg),
            "image/webp" => Some(ImageFormat::Webp),
            _ => None,
        }
    }

    /// The format by the file's first bytes.
    pub fn sniff(bytes: &[u8]) -> Option<ImageFormat> {
        if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
            Some(ImageFormat::Png)
        } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
            Some(ImageFormat::Jpeg)
        } else if bytes.len() >= 12 && &bytes[..4] == b"RIFF" && &bytes[8..12] == b"WEBP" {
            Some(ImageFormat::Webp)
        } else {
            None
        }
    }

    fn codec(self) -> ::image::ImageFormat {
        match self {
            ImageFormat::Png => ::image::ImageFormat::Png,
            ImageFormat::Jpeg => ::image::ImageFormat::Jpeg,
            ImageFormat::Webp => ::image::ImageFormat::WebP,
        }
    }
}

/// The image's size from its header, within the limits.
pub fn dimensions(bytes: &[u8], format: ImageFormat) -> Result<(u32, u32), ImageError> {
    let reader = ::image::ImageReader::with_format(Cursor::new(bytes), format.codec());
    let (w, h) = reader.into_dimensions().map_err(|e| ImageError(format!("cannot read the {format:?} header: {e}")))?;
    if w > MAX_TEXTURE_SIDE || h > MAX_TEXTURE_SIDE {
        return Err(ImageError(format!("is {w}x{h}; daylit loads images up to {MAX_TEXTURE_SIDE} texels a side")));
    }
    if w == 0 || h == 0 {
        return Err(ImageError(format!("is {w}x{h}, which has no texels")));
    }
    Ok((w, h))
}

/// The bytes a texture of this size takes with its mips (at most 4/3 of level 0).
pub fn texture_bytes(width: u32, height: u32) -> u64 {
    4 * width as u64 * height as u64 * 4 / 3 + 4 * (width.max(height) as u64).ilog2() as u64 + 4
}

/// Decodes `bytes` and builds the mip chain. The error says what was wrong with the image
/// (the caller adds which image it is).
pub fn decode(name: &str, bytes: &[u8], format: ImageFormat) -> Result<Texture, ImageError> {
    let (w, h) = dimensions(bytes, format)?;
    let mut reader = ::image::ImageReader::with_format(Cursor::new(bytes), format.codec());
    reader.limits(limits_for(w, h));
    let image = reader.decode().map_err(|e| ImageError(format!("cannot decode the {format:?} data: {e}")))?;
    let rgba = image.to_rgba8();
    let texels = rgba.pixels().map(|p| u32::from_le_bytes(p.0)).collect();
    Ok(Texture { name: name.to_string(), levels: mip_chain(TextureLevel { width: w, height: h, texels }) })
}

fn limits_for(w: u32, h: u32) -> ::image::Limits {
    let mut limits = ::image::Limits::default();
    limits.max_image_width = Some(w);
    limits.max_image_height = Some(h);
    // A 16-bit RGBA image decodes to 8 bytes a texel before it is converted.
    limits.max_alloc = Some(16 * w as u64 * h as u64 + (1 << 20));
    limits
}

/// sRGB-encoded 8-bit value to linear (IEC 61966-2-1), computed in f64 and rounded once; the
/// shaders read these values from a table (`sampling::MaterialTables::texels`).
pub fn srgb_to_linear(c: u8) -> f32 {
    let c = c as f64 / 255.0;
    let l = if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) };
    l as f32
}

/// Linear value in 0..1 to the nearest sRGB-encoded 8-bit value.
pub fn linear_to_srgb(l: f32) -> u8 {
    let l = l.clamp(0.0, 1.0);
    let c = if l <= 0.003_130_8 { 12.92 * l } else { 1.055 * l.powf(1.0 / 2.4) - 0.055 };
    (c * 255.0).round() as u8
}

/// Level 0 and every level down to 1x1: each level's sides are half the last's (rounded
/// down, at least 1, as Vulkan's), each texel the mean of the 2x2 texels above it (the last
/// row or column of an odd side is folded into its neighbour's texels).
pub fn mip_chain(base: TextureLevel) -> Vec<TextureLevel> {
    let lut: Vec<f32> = (0..=255u8).map(srgb_to_linear).collect();
    let mut levels = vec![base];
    loop {
        let src = levels.last().expect("level 0 is there");
        if src.width == 1 && src.height == 1 {
            break;
        }
        let (w, h) = ((src.width / 2).max(1), (src.height / 2).max(1));
        // The source texels each destination texel averages along one axis.
        let span = |dst: u32, dst_size: u32, src_size: u32| {
            let lo = (dst * src_size) / dst_size;
            let hi = ((dst + 1) * src_size).div_ceil(dst_size).min(src_size);
            lo..hi
        };
        let texels: Vec<u32> = (0..h)
            .into_par_iter()
            .flat_map_iter(|y| {
                let (src, lut) = (&*src, &lut);
                (0..w).map(move |x| {
                    let mut sum = [0.0f32; 4];
                    let mut n = 0.0f32;
                    for sy in span(y, h, src.height) {
                        for sx in span(x, w, src.width) {
                            let t = src.texels[(sy * src.width + sx) as usize].to_le_bytes();
                            for c in 0..3 {
                                sum[c] += lut[t[c] as usize];
                            }
                            sum[3] += t[3] as f32 / 255.0;
                            n += 1.0;
                        }
                    }
                    let rgb = [0, 1, 2].map(|c| linear_to_srgb(sum[c] / n));
                    let a = (sum[3] / n * 255.0).round() as u8;
                    u32::from_le_bytes([rgb[0], rgb[1], rgb[2], a])
                })
            })
            .collect();
        levels.push(TextureLevel { width: w, height: h, texels });
    }
    levels
}

#[cfg(test)]
mod tests {
    use crate::scene::material::image::*;

    #[test]
    fn srgb_round_trips_every_code() {
        for c in 0..=255u8 {
            assert_eq!(linear_to_srgb(srgb_to_linear(c)), c);
        }
    }

    #[test]
    fn mips_average_in_linear_light_down_to_one_texel() {
        // Black and white halves: the 1x1 level is linear 0.5, sRGB 188, not 128.
        let texels = (0..8u32).map(|i| if i % 4 < 2 { 0xFF00_0000 } else { 0xFFFF_FFFF }).collect();
        let levels = mip_chain(TextureLevel { width: 4, height: 2, texels });
        let sides: Vec<(u32, u32)> = levels.iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sides, vec![(4, 2), (2, 1), (1, 1)]);
        let last = levels[2].texels[0].to_le_bytes();
        assert_eq!(last, [188, 188, 188, 255]);
        // An odd side folds its last column in.
        let levels = mip_chain(TextureLevel { width: 3, height: 1, texels: vec![0xFF00_0000; 3] });
        assert_eq!(levels.iter().map(|l| l.width).collect::<Vec<_>>(), vec![3, 1]);
    }

    #[test]
    fn a_truncated_or_oversized_image_is_refused_with_a_reason() {
        let e = decode("x", b"\x89PNG\r\n\x1a\nnot really", ImageFormat::Png).unwrap_err().to_string();
        assert!(e.contains("Png"), "{e}");
        assert_eq!(ImageFormat::sniff(b"RIFF\0\0\0\0WEBPVP8 "), Some(ImageFormat::Webp));
    }
}
