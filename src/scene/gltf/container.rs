//! The bytes of a glTF asset: the JSON document and its buffers, from a `.gltf` text file (with
//! `data:` URIs or files beside it) or a `.glb` binary container. Every length and offset is
//! checked before it is used, so a truncated or lying file ends in an error, never a panic or
//! an allocation sized by a number the file made up.

use std::path::Path;

use base64::Engine as _;

use crate::scene::gltf::GltfError;

/// Largest file daylit reads into memory: a glTF, a GLB or one external buffer.
pub const MAX_FILE_BYTES: u64 = 2 << 30;

const GLB_MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// A glTF document split into its JSON text and, for GLB, the binary chunk.
pub struct Container<'a> {
    pub json: &'a [u8],
    pub bin: Option<&'a [u8]>,
}

fn u32_at(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// Splits the file: GLB (by its magic) or plain JSON.
pub fn split(bytes: &[u8]) -> Result<Container<'_>, GltfError> {
    if !bytes.starts_with(GLB_MAGIC) {
        return Ok(Container { json: bytes, bin: None });
    }
    let version =
        u32_at(bytes, 4).ok_or(GltfError::Format("GLB header: truncated before its version (byte 4)".into()))?;
    if version != 2 {
        return Err(GltfError::Format(format!("GLB header: version {version}, expected 2")));
    }
    let length =
        u32_at(bytes, 8).ok_or(GltfError::Format("GLB header: truncated before its length (byte 8)".into()))? as usize;
    if length > bytes.len() {
        return Err(GltfError::Format(format!(
            "GLB header: says the file is {length} bytes, it is {} (truncated)",
            bytes.len()
        )));
    }
    let body = &bytes[..length];
    let mut at = 12usize;
    let mut json = None;
    let mut bin = None;
    let mut index = 0;
    while at < body.len() {
        let chunk_len = u32_at(body, at)
            .ok_or_else(|| GltfError::Format(format!("GLB chunk {index}: truncated header at byte {at}")))?;
        let kind = u32_at(body, at + 4)
            .ok_or_else(|| GltfError::Format(format!("GLB chunk {index}: truncated header at byte {}", at + 4)))?;
        let start = at + 8;
        let end = start.checked_add(chunk_len as usize).filter(|&e| e <= body.len()).ok_or_else(|| {
            format!("GLB chunk {index}: {chunk_len} bytes from byte {start} run past the end ({})", body.len())
        })?;
        let data = &body[start..end];
        match (index, kind) {
            (0, CHUNK_JSON) => json = Some(data),
            (0, other) => {
                return Err(GltfError::Format(format!("GLB chunk 0: type 0x{other:08X}, expected JSON (0x4E4F534A)")))
            }
            (1, CHUNK_BIN) => bin = Some(data),
            // Unknown chunk types are to be ignored (glTF 2.0, 4.4.3.1).
            _ => {}
        }
        // Chunks are 4-byte aligned; a file that ends mid-padding simply ends the loop.
        at = end.div_ceil(4) * 4;
        index += 1;
    }
    let json = json.ok_or(GltfError::Format("GLB: no JSON chunk".into()))?;
    Ok(Container { json, bin })
}

/// Where external buffers come from: files beside the glTF, or nowhere (fuzzing, tests).
pub trait ExternalFiles {
    fn read(&self, uri: &str) -> Result<Vec<u8>, GltfError>;
}

/// Files relative to the folder of the glTF.
pub struct Beside<'a>(pub &'a Path);

impl ExternalFiles for Beside<'_> {
    fn read(&self, uri: &str) -> Result<Vec<u8>, GltfError> {
        let rel = percent_decode(uri)?;
        let path = self.0.join(&rel);
        read_limited(&path)
    }
}

/// No external files: every reference to one is an error.
pub struct NoFiles;

impl ExternalFiles for NoFiles {
    fn read(&self, uri: &str) -> Result<Vec<u8>, GltfError> {
        Err(GltfError::File(format!("external file '{uri}' cannot be read here (only embedded data)")))
    }
}

/// Reads a whole file, refusing one larger than `MAX_FILE_BYTES` before reading it.
pub fn read_limited(path: &Path) -> Result<Vec<u8>, GltfError> {
    let meta = std::fs::metadata(path).map_err(|e| GltfError::File(format!("{}: {e}", path.display())))?;
    if !meta.is_file() {
        return Err(GltfError::File(format!("{}: not a file", path.display())));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(GltfError::File(format!(
            "{}: {} bytes is larger than the {} bytes daylit reads into memory",
            path.display(),
            meta.len(),
            MAX_FILE_BYTES
        )));
    }
    std::fs::read(path).map_err(|e| GltfError::File(format!("{}: {e}", path.display())))
}

/// `%20` and friends in a URI path (RFC 3986); glTF URIs are percent-encoded.
fn percent_decode(uri: &str) -> Result<String, GltfError> {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes.get(i + 1..i + 3).and_then(|h| std::str::from_utf8(h).ok());
            let v = hex
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| GltfError::Invalid(format!("URI '{uri}': bad percent escape at character {i}")))?;
            out.push(v);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| GltfError::Invalid(format!("URI '{uri}' does not decode to UTF-8")))
}

/// The bytes of buffer `index`: the GLB binary chunk, a `data:` URI, or an external file.
/// `declared` is the buffer's `byteLength`; the data must hold at least that many bytes.
pub fn buffer_bytes(
    index: usize,
    uri: Option<&str>,
    declared: u64,
    glb_bin: Option<&[u8]>,
    files: &dyn ExternalFiles,
) -> Result<Vec<u8>, GltfError> {
    let what = format!("buffers[{index}]");
    if declared > MAX_FILE_BYTES {
        return Err(GltfError::Invalid(format!(
            "{what}: byteLength {declared} is larger than the {MAX_FILE_BYTES} bytes daylit loads"
        )));
    }
    let data = match uri {
        None => match (index, glb_bin) {
            (0, Some(bin)) => bin.to_vec(),
            (0, None) => {
                return Err(GltfError::Invalid(format!("{what}: has no uri and the file has no GLB binary chunk")))
            }
            _ => {
                return Err(GltfError::Invalid(format!(
                    "{what}: has no uri (only buffer 0 of a GLB may use the binary chunk)"
                )))
            }
        },
        Some(uri) if uri.starts_with("data:") => {
            decode_data_uri(uri).map_err(|e| GltfError::Invalid(format!("{what}: {e}")))?
        }
        Some(uri) => files.read(uri).map_err(|e| GltfError::Invalid(format!("{what}: {e}")))?,
    };
    if (data.len() as u64) < declared {
        return Err(GltfError::Invalid(format!(
            "{what}: byteLength is {declared} but the data holds only {} bytes",
            data.len()
        )));
    }
    Ok(data)
}

pub fn decode_data_uri(uri: &str) -> Result<Vec<u8>, GltfError> {
    let comma = uri.find(',').ok_or(GltfError::Invalid("data URI without a ',' before its data".into()))?;
    let (header, payload) = (&uri[5..comma], &uri[comma + 1..]);
    if !header.ends_with(";base64") {
        return Err(GltfError::Invalid(format!(
            "data URI '{}...' is not base64 (only base64 data URIs are supported)",
            &uri[..comma]
        )));
    }
    base64::engine::general_purpose::STANDARD
        .decode(payload.trim_end())
        .map_err(|e| GltfError::Invalid(format!("data URI: invalid base64: {e}")))
}

#[cfg(test)]
mod tests {
    use crate::scene::gltf::container::*;

    fn glb(chunks: &[(u32, &[u8])]) -> Vec<u8> {
        let mut body = Vec::new();
        for (kind, data) in chunks {
            body.extend((data.len() as u32).to_le_bytes());
            body.extend(kind.to_le_bytes());
            body.extend(*data);
            while body.len() % 4 != 0 {
                body.push(b' ');
            }
        }
        let mut out = b"glTF".to_vec();
        out.extend(2u32.to_le_bytes());
        out.extend((12 + body.len() as u32).to_le_bytes());
        out.extend(body);
        out
    }

    #[test]
    fn glb_chunks_are_found_and_truncation_is_named() {
        let file = glb(&[(CHUNK_JSON, b"{}"), (CHUNK_BIN, &[1, 2, 3, 4])]);
        let c = split(&file).unwrap();
        assert_eq!(c.json, b"{}");
        assert_eq!(c.bin, Some(&[1u8, 2, 3, 4][..]));
        let e = split(&file[..file.len() - 3]).err().unwrap();
        assert!(matches!(e, GltfError::Format(_)), "{e:?}");
        let e = e.to_string();
        assert!(e.contains("truncated"), "{e}");
        // A chunk that claims more bytes than the file has.
        let mut lying = file.clone();
        lying[12..16].copy_from_slice(&1000u32.to_le_bytes());
        assert!(split(&lying).err().unwrap().to_string().contains("run past the end"));
    }

    #[test]
    fn data_uris_decode_and_short_buffers_are_refused() {
        let ok = buffer_bytes(0, Some("data:application/octet-stream;base64,AAECAw=="), 4, None, &NoFiles).unwrap();
        assert_eq!(ok, vec![0, 1, 2, 3]);
        let e = buffer_bytes(0, Some("data:application/octet-stream;base64,AAECAw=="), 8, None, &NoFiles)
            .unwrap_err()
            .to_string();
        assert!(e.contains("byteLength is 8") && e.contains("only 4 bytes"), "{e}");
        let e = buffer_bytes(0, None, 1 << 40, None, &NoFiles).unwrap_err().to_string();
        assert!(e.contains("larger than"), "{e}");
        assert_eq!(percent_decode("my%20mesh.bin").unwrap(), "my mesh.bin");
    }
}
