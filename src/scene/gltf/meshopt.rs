//! `EXT_meshopt_compression`: buffer views whose bytes are meshoptimizer streams (what
//! gltfpack and gltf-transform write by default). Each such view is decoded into a buffer of
//! its own, and the view is pointed at it, so the accessor reader sees plain data with every
//! bound checked as usual. The extension's fields are read from the JSON directly: the typed
//! model keeps no unknown extensions.

use ::gltf::json::validation::USize64;
use ::gltf::json::{Index, Root};
use serde_json::Value;

use crate::scene::gltf::GltfError;

pub const EXTENSION: &str = "EXT_meshopt_compression";

/// The most bytes one view may decode to.
const MAX_DECODED_BYTES: u64 = 1 << 31;

/// Whether buffer `index` is a fallback the extension stands in for (no data to load).
pub fn is_fallback(json: &Value, index: usize) -> bool {
    json["buffers"][index]["extensions"][EXTENSION]["fallback"].as_bool() == Some(true)
}

/// Decodes every compressed view into a new buffer (appended to `buffers`) and points the view
/// at it.
pub fn decode_views(json: &Value, root: &mut Root, buffers: &mut Vec<Vec<u8>>) -> Result<(), GltfError> {
    for (i, view) in json["bufferViews"].as_array().into_iter().flatten().enumerate() {
        let Some(ext) = view["extensions"].get(EXTENSION) else { continue };
        let at = format!("bufferViews[{i}].extensions.{EXTENSION}");
        let decoded = decode(ext, buffers, &at)?;
        let len = decoded.len() as u64;
        buffers.push(decoded);
        let target = root.buffer_views.get_mut(i).ok_or_else(|| GltfError::Invalid(format!("{at}: no such view")))?;
        target.buffer = Index::new(buffers.len() as u32 - 1);
        target.byte_offset = Some(USize64(0));
        target.byte_length = USize64(len);
    }
    Ok(())
}

fn field(ext: &Value, name: &str, at: &str) -> Result<u64, GltfError> {
    ext[name].as_u64().ok_or_else(|| GltfError::Invalid(format!("{at}.{name} is missing or not a whole number")))
}

fn decode(ext: &Value, buffers: &[Vec<u8>], at: &str) -> Result<Vec<u8>, GltfError> {
    let buffer = field(ext, "buffer", at)? as usize;
    let offset = ext["byteOffset"].as_u64().unwrap_or(0);
    let length = field(ext, "byteLength", at)?;
    let stride = field(ext, "byteStride", at)?;
    let count = field(ext, "count", at)?;
    let mode = ext["mode"].as_str().unwrap_or("");
    let filter = ext["filter"].as_str().unwrap_or("NONE");
    let source = buffers.get(buffer).ok_or_else(|| {
        GltfError::Invalid(format!("{at}.buffer {buffer} does not exist (the file has {} buffers)", buffers.len()))
    })?;
    let end = offset.checked_add(length).filter(|&e| e <= source.len() as u64).ok_or_else(|| {
        GltfError::Invalid(format!(
            "{at}: byteOffset {offset} + byteLength {length} runs past buffer {buffer}'s {} bytes",
            source.len()
        ))
    })?;
    let encoded = &source[offset as usize..end as usize];
    let size = count.checked_mul(stride).filter(|&s| s <= MAX_DECODED_BYTES).ok_or_else(|| {
        GltfError::Invalid(format!("{at}: {count} elements of {stride} bytes is more than daylit decodes"))
    })?;
    let mut out = vec![0u8; size as usize];
    let (count, stride) = (count as usize, stride as usize);
    // SAFETY (all three): `out` holds count × stride bytes; the decoders read at most
    // `encoded.len()` bytes and are safe on untrusted input (they fail, or write garbage into
    // `out`, never outside it).
    let status = match mode {
        "ATTRIBUTES" => {
            if stride % 4 != 0 || stride > 256 {
                return Err(GltfError::Invalid(format!("{at}.byteStride {stride} must be a multiple of 4 up to 256")));
            }
            unsafe {
                meshopt::ffi::meshopt_decodeVertexBuffer(
                    out.as_mut_ptr().cast(),
                    count,
                    stride,
                    encoded.as_ptr(),
                    encoded.len(),
                )
            }
        }
        "TRIANGLES" | "INDICES" => {
            if stride != 2 && stride != 4 {
                return Err(GltfError::Invalid(format!("{at}.byteStride {stride} must be 2 or 4 for indices")));
            }
            if mode == "TRIANGLES" && count % 3 != 0 {
                return Err(GltfError::Invalid(format!("{at}.count {count} is not a whole number of triangles")));
            }
            let decode = match mode {
                "TRIANGLES" => meshopt::ffi::meshopt_decodeIndexBuffer,
                _ => meshopt::ffi::meshopt_decodeIndexSequence,
            };
            unsafe { decode(out.as_mut_ptr().cast(), count, stride, encoded.as_ptr(), encoded.len()) }
        }
        other => {
            return Err(GltfError::Invalid(format!("{at}.mode '{other}' is not ATTRIBUTES, TRIANGLES or INDICES")))
        }
    };
    if status != 0 {
        return Err(GltfError::Invalid(format!("{at}: the {mode} stream does not decode (meshopt error {status})")));
    }
    // Filters undo the encoder's quantisation transforms in place.
    let filter_ok = match (filter, mode) {
        ("NONE", _) => true,
        ("OCTAHEDRAL", "ATTRIBUTES") if stride == 4 || stride == 8 => {
            unsafe { meshopt::ffi::meshopt_decodeFilterOct(out.as_mut_ptr().cast(), count, stride) };
            true
        }
        ("QUATERNION", "ATTRIBUTES") if stride == 8 => {
            unsafe { meshopt::ffi::meshopt_decodeFilterQuat(out.as_mut_ptr().cast(), count, stride) };
            true
        }
        ("EXPONENTIAL", "ATTRIBUTES") => {
            unsafe { meshopt::ffi::meshopt_decodeFilterExp(out.as_mut_ptr().cast(), count, stride) };
            true
        }
        _ => false,
    };
    if !filter_ok {
        return Err(GltfError::Invalid(format!("{at}.filter '{filter}' does not apply to {mode} of stride {stride}")));
    }
    Ok(out)
}
