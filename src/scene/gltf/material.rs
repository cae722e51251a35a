//! glTF materials as daylit draws them: the base colour texture (its `texCoord` set, its
//! sampler and `KHR_texture_transform`), the alpha mode and cutoff. Read from the JSON itself,
//! since the typed model keeps neither the extensions nor a texture without a core source.
//! Images are read only when a drawn primitive uses them, each once however many materials
//! share it, and decoded in parallel; `EXT_texture_webp` sources are preferred where given.

use std::collections::BTreeMap;
use std::sync::Arc;

use ::gltf::json::Root;
use glam::Vec2;
use rayon::prelude::*;
use serde_json::Value;

use crate::scene::gltf::{accessor, container, GltfError};
use crate::scene::material::image::{self, ImageError, ImageFormat, MAX_TEXTURE_BYTES};
use crate::scene::material::{AlphaMode, Material, MipFilter, Sampler, Texture, Wrap};

pub const WEBP: &str = "EXT_texture_webp";
pub const EMISSIVE_STRENGTH: &str = "KHR_materials_emissive_strength";
/// glTF's emissive values are taken as cd/m² (times `emissiveStrength`); the renderer's
/// radiance unit is kcd/m².
const EMISSIVE_UNIT: f64 = 1e-3;
/// The most radiance a material may emit, kcd/m² (the sun's disc is about 2·10⁶).
const MAX_EMISSION: f64 = 1e9;
pub const TEXTURE_TRANSFORM: &str = "KHR_texture_transform";

/// How a primitive's texture coordinates reach its base colour texture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UvMapping {
    /// Which `TEXCOORD_n`.
    pub set: u32,
    /// `KHR_texture_transform` as rows: u' = m[0] · (u, v, 1), v' = m[1] · (u, v, 1).
    pub matrix: [[f32; 3]; 2],
}

impl UvMapping {
    pub fn apply(&self, uv: Vec2) -> Vec2 {
        let [a, b] = self.matrix;
        Vec2::new(a[0] * uv.x + a[1] * uv.y + a[2], b[0] * uv.x + b[1] * uv.y + b[2])
    }
}

/// One of the file's materials, its texture still an index into the file's images.
#[derive(Debug, Clone)]
pub struct FileMaterial {
    pub material: Material,
    pub image: Option<usize>,
    pub uv: Option<UvMapping>,
    /// The base colour factor (linear RGBA).
    pub factor: [f32; 4],
    /// The emissive texture's image.
    pub emissive_image: Option<usize>,
}

fn number(v: &Value, key: &str) -> Option<f64> {
    v.get(key).and_then(Value::as_f64)
}

fn pair(v: &Value, key: &str, default: [f64; 2]) -> [f64; 2] {
    match v.get(key).and_then(Value::as_array) {
        Some(a) if a.len() == 2 => [a[0].as_f64().unwrap_or(default[0]), a[1].as_f64().unwrap_or(default[1])],
        _ => default,
    }
}

/// Every material of the file (parsing only: no image is read here). A material whose texture
/// cannot be used is used with its factor, and `warn` hears why.
pub fn parse(json: &Value, root: &Root, warn: &mut dyn FnMut(String)) -> Result<Vec<FileMaterial>, GltfError> {
    let empty = Vec::new();
    let materials = json.get("materials").and_then(Value::as_array).unwrap_or(&empty);
    let textures = json.get("textures").and_then(Value::as_array).unwrap_or(&empty);
    let samplers = json.get("samplers").and_then(Value::as_array).unwrap_or(&empty);
    let mut out = Vec::with_capacity(materials.len());
    let mut blend_warned = false;
    for (i, m) in materials.iter().enumerate() {
        let at = format!("materials[{i}]");
        let name = m.get("name").and_then(Value::as_str).map_or_else(|| at.clone(), |n| format!("{at} '{n}'"));
        let pbr = m.get("pbrMetallicRoughness").unwrap_or(&Value::Null);
        let factor = match pbr.get("baseColorFactor").and_then(Value::as_array) {
            None => [1.0; 4],
            Some(f) if f.len() == 4 => {
                let f: Vec<f32> = f.iter().map(|c| c.as_f64().unwrap_or(f64::NAN) as f32).collect();
                if !f.iter().all(|c| (0.0..=1.0).contains(c)) {
                    return Err(GltfError::Invalid(format!("{at}.baseColorFactor {f:?} is not four numbers in 0..1")));
                }
                [f[0], f[1], f[2], f[3]]
            }
            Some(f) => return Err(GltfError::Invalid(format!("{at}.baseColorFactor has {} numbers, not 4", f.len()))),
        };
        let alpha = match m.get("alphaMode").and_then(Value::as_str).unwrap_or("OPAQUE") {
            "OPAQUE" => AlphaMode::Opaque,
            "MASK" => {
                let cutoff = number(m, "alphaCutoff").unwrap_or(0.5);
                if !(cutoff >= 0.0 && cutoff.is_finite()) {
                    return Err(GltfError::Invalid(format!("{at}.alphaCutoff {cutoff} is not a number >= 0")));
                }
                AlphaMode::Mask { cutoff: cutoff as f32 }
            }
            "BLEND" => {
                if !blend_warned {
                    warn(format!(
                        "{name} uses alphaMode BLEND: daylit draws it and its shadow where alpha >= 0.5, without blending"
                    ));
                    blend_warned = true;
                }
                AlphaMode::Blend
            }
            other => return Err(GltfError::Invalid(format!("{at}.alphaMode '{other}' is not OPAQUE, MASK or BLEND"))),
        };
        let mut material = Material { name: name.clone(), alpha, ..Material::plain() };
        let (mut image, mut uv) = (None, None);
        if let Some(info) = pbr.get("baseColorTexture") {
            let (t, texture, source) =
                texture_source(info, textures, root, &format!("{at}.baseColorTexture"), &name, warn)?;
            image = source;
            if let Some(s) = texture.get("sampler").and_then(Value::as_u64) {
                let sampler = samplers.get(s as usize).ok_or_else(|| {
                    GltfError::Invalid(format!(
                        "textures[{t}].sampler {s} does not exist (the file has {} samplers)",
                        samplers.len()
                    ))
                })?;
                material.sampler =
                    parse_sampler(sampler).map_err(|e| GltfError::Invalid(format!("samplers[{s}]: {e}")))?;
            }
            let _ = t;
            uv = Some(uv_mapping(info).map_err(|e| GltfError::Invalid(format!("{at}.baseColorTexture: {e}")))?);
        }
        let emissive = emissive_factor(m).map_err(|e| GltfError::Invalid(format!("{at}.{e}")))?;
        material.emissive = emissive;
        let mut emissive_image = None;
        if let (Some(info), true) = (m.get("emissiveTexture"), emissive.iter().any(|c| *c > 0.0)) {
            let (_, _, source) = texture_source(info, textures, root, &format!("{at}.emissiveTexture"), &name, warn)?;
            let mapping = uv_mapping(info).map_err(|e| GltfError::Invalid(format!("{at}.emissiveTexture: {e}")))?;
            // Vertices carry one texture coordinate: the emissive texture needs the base colour's.
            match uv {
                Some(base) if image.is_some() && base != mapping => warn(format!(
                    "{name}: emissiveTexture reads other texture coordinates than baseColorTexture; its emissiveFactor is used alone"
                )),
                _ => {
                    emissive_image = source;
                    if image.is_none() {
                        uv = Some(mapping);
                    }
                }
            }
        }
        out.push(FileMaterial { material, image, uv, factor, emissive_image });
    }
    Ok(out)
}

/// The image a textureInfo's texture reads (`EXT_texture_webp`'s where given), or `None` with
/// a warning where it has none daylit reads; with the texture's index and JSON.
fn texture_source<'a>(
    info: &Value,
    textures: &'a [Value],
    root: &Root,
    at: &str,
    name: &str,
    warn: &mut dyn FnMut(String),
) -> Result<(usize, &'a Value, Option<usize>), GltfError> {
    let texture_index = info.get("index").and_then(Value::as_u64).map(|t| t as usize);
    let texture = texture_index.and_then(|t| textures.get(t)).ok_or_else(|| {
        GltfError::Invalid(format!(
            "{at}.index {texture_index:?} does not name one of the file's {} textures",
            textures.len()
        ))
    })?;
    let t = texture_index.unwrap_or(0);
    let webp = texture.pointer(&format!("/extensions/{WEBP}/source")).and_then(Value::as_u64);
    let core = texture.get("source").and_then(Value::as_u64);
    match webp.or(core) {
        Some(source) if (source as usize) < root.images.len() => Ok((t, texture, Some(source as usize))),
        Some(source) => Err(GltfError::Invalid(format!(
            "textures[{t}].source {source} does not exist (the file has {} images)",
            root.images.len()
        ))),
        None => {
            let only = texture.get("extensions").and_then(Value::as_object).map(|e| e.keys().cloned());
            let only: Vec<String> = only.into_iter().flatten().collect();
            warn(format!(
                "textures[{t}] (of {name}) has no image daylit reads{}; the material uses its factor",
                if only.is_empty() { String::new() } else { format!(" (only {})", only.join(", ")) }
            ));
            Ok((t, texture, None))
        }
    }
}

/// `emissiveFactor` times `KHR_materials_emissive_strength`, in the renderer's unit.
fn emissive_factor(m: &Value) -> Result<[f32; 3], GltfError> {
    let factor = match m.get("emissiveFactor").and_then(Value::as_array) {
        None => return Ok([0.0; 3]),
        Some(f) if f.len() == 3 => [0, 1, 2].map(|i| f[i].as_f64().unwrap_or(f64::NAN)),
        Some(f) => return Err(GltfError::Invalid(format!("emissiveFactor has {} numbers, not 3", f.len()))),
    };
    if !factor.iter().all(|c| (0.0..=1.0).contains(c)) {
        return Err(GltfError::Invalid(format!("emissiveFactor {factor:?} is not three numbers in 0..1")));
    }
    let strength = m.pointer(&format!("/extensions/{EMISSIVE_STRENGTH}/emissiveStrength")).and_then(Value::as_f64);
    let strength = strength.unwrap_or(1.0);
    if !(strength >= 0.0 && strength.is_finite()) {
        return Err(GltfError::Invalid(format!(
            "extensions.{EMISSIVE_STRENGTH}.emissiveStrength {strength} is not a number >= 0"
        )));
    }
    // Bounded so that no product downstream overflows f32: far above the sun's radiance.
    Ok(factor.map(|c| (c * strength * EMISSIVE_UNIT).min(MAX_EMISSION) as f32))
}

fn parse_sampler(s: &Value) -> Result<Sampler, GltfError> {
    let wrap = |key: &str| match s.get(key).and_then(Value::as_u64) {
        None | Some(10497) => Ok(Wrap::Repeat),
        Some(33071) => Ok(Wrap::ClampToEdge),
        Some(33648) => Ok(Wrap::MirroredRepeat),
        Some(other) => {
            Err(GltfError::Invalid(format!("{key} {other} is not a glTF wrap mode (10497, 33071 or 33648)")))
        }
    };
    let mag_linear = match s.get("magFilter").and_then(Value::as_u64) {
        None | Some(9729) => true,
        Some(9728) => false,
        Some(other) => {
            return Err(GltfError::Invalid(format!("magFilter {other} is not NEAREST (9728) or LINEAR (9729)")))
        }
    };
    let (min_linear, mip) = match s.get("minFilter").and_then(Value::as_u64) {
        None | Some(9987) => (true, MipFilter::Linear),
        Some(9728) => (false, MipFilter::None),
        Some(9729) => (true, MipFilter::None),
        Some(9984) => (false, MipFilter::Nearest),
        Some(9985) => (true, MipFilter::Nearest),
        Some(9986) => (false, MipFilter::Linear),
        Some(other) => {
            return Err(GltfError::Invalid(format!(
                "minFilter {other} is not a glTF minification filter (9728, 9729, 9984-9987)"
            )))
        }
    };
    Ok(Sampler { wrap_s: wrap("wrapS")?, wrap_t: wrap("wrapT")?, mag_linear, min_linear, mip })
}

/// The texture coordinate set and `KHR_texture_transform` of a textureInfo. The rotation turns
/// the coordinates as the Khronos sample `TextureTransformTest` expects (u' = cos·u + sin·v,
/// v' = −sin·u + cos·v, after the scale and before the offset).
fn uv_mapping(info: &Value) -> Result<UvMapping, GltfError> {
    let mut set = info.get("texCoord").and_then(Value::as_u64).unwrap_or(0) as u32;
    let mut matrix = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    if let Some(t) = info.pointer(&format!("/extensions/{TEXTURE_TRANSFORM}")) {
        let [ox, oy] = pair(t, "offset", [0.0, 0.0]);
        let [sx, sy] = pair(t, "scale", [1.0, 1.0]);
        let r = number(t, "rotation").unwrap_or(0.0);
        if ![ox, oy, sx, sy, r].iter().all(|v| v.is_finite()) {
            return Err(GltfError::Invalid(format!("{TEXTURE_TRANSFORM} has a non-finite offset, scale or rotation")));
        }
        let (s, c) = r.sin_cos();
        matrix = [[(c * sx) as f32, (s * sy) as f32, ox as f32], [(-s * sx) as f32, (c * sy) as f32, oy as f32]];
        if let Some(over) = t.get("texCoord").and_then(Value::as_u64) {
            set = over as u32;
        }
    }
    Ok(UvMapping { set, matrix })
}

/// Reads and decodes `images` (indices into the file's images), each once; returns them in
/// that order. An image that cannot be read or decoded (a missing file, a corrupt PNG) is
/// `None`, and `warn` hears which and why: its materials fall back to their factor, as the
/// rest of the model is fine. The texture budget is checked from the headers before any image
/// is decoded, and exceeding it is an error.
pub fn load_images(
    root: &Root,
    buffers: &[Vec<u8>],
    files: &dyn container::ExternalFiles,
    images: &[usize],
    warn: &mut dyn FnMut(String),
) -> Result<Vec<Option<Arc<Texture>>>, GltfError> {
    let mut sources = Vec::with_capacity(images.len());
    let fallback = "; its materials use their base colour factor";
    for &i in images {
        let img = &root.images[i];
        let name = match (&img.uri, &img.name) {
            (Some(uri), _) if !uri.starts_with("data:") => format!("images[{i}] ('{uri}')"),
            (_, Some(n)) => format!("images[{i}] ('{n}')"),
            _ => format!("images[{i}]"),
        };
        let bytes = match (&img.uri, img.buffer_view) {
            (Some(uri), _) if uri.starts_with("data:") => container::decode_data_uri(uri),
            (Some(uri), _) => files.read(uri),
            (None, Some(view)) => {
                accessor::view_bytes(root, buffers, view.value(), &format!("images[{i}]")).map(<[u8]>::to_vec)
            }
            (None, None) => Err(GltfError::Invalid("has neither a uri nor a bufferView".into())),
        };
        let bytes = match bytes {
            Ok(b) => b,
            Err(e) => {
                warn(format!("{name}: {e}{fallback}"));
                sources.push(None);
                continue;
            }
        };
        let mime = img.mime_type.as_ref().map(|m| m.0.as_str());
        let Some(format) = ImageFormat::sniff(&bytes).or_else(|| mime.and_then(ImageFormat::from_mime)) else {
            let mime = mime.unwrap_or("not given");
            warn(format!("{name}: is not a PNG, JPEG or WebP image (mimeType {mime}){fallback}"));
            sources.push(None);
            continue;
        };
        sources.push(Some((name, bytes, format)));
    }
    let sizes: Vec<Result<(u32, u32), ImageError>> = sources
        .par_iter()
        .map(|s| match s {
            Some((name, bytes, format)) => {
                image::dimensions(bytes, *format).map_err(|e| ImageError(format!("{name}: {e}")))
            }
            None => Ok((0, 0)),
        })
        .collect();
    for (source, size) in sources.iter_mut().zip(&sizes) {
        if let Err(e) = size {
            warn(format!("{e}{fallback}"));
            *source = None;
        }
    }
    let sizes: Vec<(u32, u32)> = sizes.into_iter().map(|s| s.unwrap_or((0, 0))).collect();
    let total: u64 = sizes.iter().filter(|s| s.0 > 0).map(|&(w, h)| image::texture_bytes(w, h)).sum();
    if total > MAX_TEXTURE_BYTES {
        let mut largest: BTreeMap<u64, &str> = BTreeMap::new();
        for (source, &(w, h)) in sources.iter().zip(&sizes) {
            if let Some((name, _, _)) = source {
                largest.insert(image::texture_bytes(w, h), name);
            }
        }
        let top: Vec<&str> = largest.values().rev().take(3).copied().collect();
        return Err(GltfError::Invalid(format!(
            "the textures take {} MiB with their mips, more than the {} MiB daylit loads (the largest: {})",
            total >> 20,
            MAX_TEXTURE_BYTES >> 20,
            top.join(", ")
        )));
    }
    let decoded: Vec<Option<Result<Texture, ImageError>>> = sources
        .into_par_iter()
        .map(|s| {
            s.map(|(name, bytes, format)| {
                image::decode(&name, &bytes, format).map_err(|e| ImageError(format!("{name}: {e}")))
            })
        })
        .collect();
    Ok(decoded
        .into_iter()
        .map(|d| match d? {
            Ok(t) => Some(Arc::new(t)),
            Err(e) => {
                warn(format!("{e}{fallback}"));
                None
            }
        })
        .collect())
}
