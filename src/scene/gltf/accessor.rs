//! Typed reads of glTF accessors with every bound checked in 64-bit arithmetic: the accessor
//! against its buffer view, the view against its buffer, the stride against the element size,
//! the count against daylit's limit. A message names the accessor and the number that is wrong.

use ::gltf::json::accessor::{ComponentType, Type};
use ::gltf::json::validation::Checked;
use ::gltf::json::Root;

use crate::scene::gltf::GltfError;

/// The most elements daylit reads from one accessor (vertices or indices).
pub const MAX_ELEMENTS: u64 = 1 << 27;

/// What an attribute may hold: element type and the component types allowed for it.
pub struct Expect {
    pub types: &'static [Type],
    pub components: &'static [ComponentType],
}

fn component_size(c: ComponentType) -> u64 {
    match c {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    }
}

fn component_count(t: Type) -> u64 {
    match t {
        Type::Scalar => 1,
        Type::Vec2 => 2,
        Type::Vec3 => 3,
        Type::Vec4 | Type::Mat2 => 4,
        Type::Mat3 => 9,
        Type::Mat4 => 16,
    }
}

fn component_name(c: ComponentType) -> &'static str {
    match c {
        ComponentType::I8 => "BYTE (5120)",
        ComponentType::U8 => "UNSIGNED_BYTE (5121)",
        ComponentType::I16 => "SHORT (5122)",
        ComponentType::U16 => "UNSIGNED_SHORT (5123)",
        ComponentType::U32 => "UNSIGNED_INT (5125)",
        ComponentType::F32 => "FLOAT (5126)",
    }
}

fn type_name(t: Type) -> &'static str {
    match t {
        Type::Scalar => "SCALAR",
        Type::Vec2 => "VEC2",
        Type::Vec3 => "VEC3",
        Type::Vec4 => "VEC4",
        Type::Mat2 => "MAT2",
        Type::Mat3 => "MAT3",
        Type::Mat4 => "MAT4",
    }
}

/// Where an accessor's elements lie: `count` elements of `components` values of `component`,
/// starting at `offset` in `bytes`, `stride` bytes apart (`bytes` is empty for an accessor
/// without a buffer view, whose elements are all zero).
struct Layout<'a> {
    bytes: &'a [u8],
    offset: usize,
    stride: usize,
    count: usize,
    components: usize,
    component: ComponentType,
    normalized: bool,
    /// A sparse accessor's substitutions (glTF 2.0, 3.6.2.3): the elements replaced, in
    /// increasing order, and their new values (tightly packed, same element type).
    sparse: Option<(Vec<u32>, Box<Layout<'a>>)>,
}

/// `count` tightly packed elements of `elem` bytes from byte `offset` of buffer view `view`:
/// the buffer and where they start, with every bound checked.
fn packed<'a>(
    root: &Root,
    buffers: &'a [Vec<u8>],
    view: usize,
    offset: u64,
    count: u64,
    elem: u64,
    at: &str,
) -> Result<(&'a [u8], usize), GltfError> {
    let v = root.buffer_views.get(view).ok_or_else(|| {
        GltfError::Invalid(format!(
            "{at}.bufferView {view} does not exist (the file has {} buffer views)",
            root.buffer_views.len()
        ))
    })?;
    let bi = v.buffer.value();
    let buffer = buffers.get(bi).ok_or_else(|| {
        GltfError::Invalid(format!(
            "bufferViews[{view}].buffer {bi} does not exist (the file has {} buffers)",
            buffers.len()
        ))
    })?;
    let view_offset = v.byte_offset.map_or(0, |o| o.0);
    let view_len = v.byte_length.0;
    let need = count.checked_mul(elem).and_then(|n| n.checked_add(offset));
    if view_offset.checked_add(view_len).is_none_or(|e| e > buffer.len() as u64) {
        return Err(GltfError::Invalid(format!("bufferViews[{view}] runs past buffer {bi}'s {} bytes", buffer.len())));
    }
    match need {
        Some(n) if n <= view_len => Ok((buffer.as_slice(), (view_offset + offset) as usize)),
        _ => Err(GltfError::Invalid(format!(
            "{at}: {count} elements of {elem} bytes from byte {offset} run past bufferViews[{view}]'s {view_len} bytes"
        ))),
    }
}

/// The bytes of buffer view `view` (an image's).
pub fn view_bytes<'a>(root: &Root, buffers: &'a [Vec<u8>], view: usize, at: &str) -> Result<&'a [u8], GltfError> {
    let len = root.buffer_views.get(view).map_or(0, |v| v.byte_length.0);
    let (buffer, start) = packed(root, buffers, view, 0, len, 1, at)?;
    Ok(&buffer[start..start + len as usize])
}

fn layout<'a>(root: &Root, buffers: &'a [Vec<u8>], index: u32, expect: &Expect) -> Result<Layout<'a>, GltfError> {
    let n_acc = root.accessors.len();
    let acc = root.accessors.get(index as usize).ok_or_else(|| {
        GltfError::Invalid(format!("accessor {index} does not exist (the file has {n_acc} accessors)"))
    })?;
    let at = format!("accessors[{index}]");
    let component = match acc.component_type {
        Checked::Valid(c) => c.0,
        Checked::Invalid => return Err(GltfError::Invalid(format!("{at}.componentType is not a glTF component type"))),
    };
    let ty = match acc.type_ {
        Checked::Valid(t) => t,
        Checked::Invalid => return Err(GltfError::Invalid(format!("{at}.type is not a glTF accessor type"))),
    };
    if !expect.types.contains(&ty) || !expect.components.contains(&component) {
        let types: Vec<&str> = expect.types.iter().map(|&t| type_name(t)).collect();
        let comps: Vec<&str> = expect.components.iter().map(|&c| component_name(c)).collect();
        return Err(GltfError::Invalid(format!(
            "{at} is {} of {}; expected {} of {}",
            type_name(ty),
            component_name(component),
            types.join(" or "),
            comps.join(" or ")
        )));
    }
    let count = acc.count.0;
    if count > MAX_ELEMENTS {
        return Err(GltfError::Invalid(format!(
            "{at}.count {count} is more than the {MAX_ELEMENTS} elements daylit reads per accessor"
        )));
    }
    let csize = component_size(component);
    let elem = csize * component_count(ty);
    let acc_offset = acc.byte_offset.map_or(0, |o| o.0);
    let sparse = match &acc.sparse {
        Some(sp) => Some(sparse_of(root, buffers, sp, count, component, ty, acc.normalized, &at)?),
        None => None,
    };
    let Some(view_index) = acc.buffer_view else {
        // No buffer view: every element is zero (glTF 2.0, 3.6.2.1), or what the sparse
        // substitutions put there.
        return Ok(Layout {
            bytes: &[],
            offset: 0,
            stride: 0,
            count: count as usize,
            components: component_count(ty) as usize,
            component,
            normalized: acc.normalized,
            sparse,
        });
    };
    let vi = view_index.value();
    let n_views = root.buffer_views.len();
    let view = root.buffer_views.get(vi).ok_or_else(|| {
        GltfError::Invalid(format!("{at}.bufferView {vi} does not exist (the file has {n_views} buffer views)"))
    })?;
    let vat = format!("bufferViews[{vi}]");
    let bi = view.buffer.value();
    let buffer = buffers.get(bi).ok_or_else(|| {
        GltfError::Invalid(format!("{vat}.buffer {bi} does not exist (the file has {} buffers)", buffers.len()))
    })?;
    let view_offset = view.byte_offset.map_or(0, |o| o.0);
    let view_len = view.byte_length.0;
    let view_end = view_offset.checked_add(view_len).filter(|&e| e <= buffer.len() as u64).ok_or_else(|| {
        format!(
            "{vat}: byteOffset {view_offset} + byteLength {view_len} runs past buffer {bi}'s {} bytes",
            buffer.len()
        )
    })?;
    let stride = match view.byte_stride {
        Some(s) => s.0 as u64,
        None => elem,
    };
    if stride < elem || stride > 252 {
        return Err(GltfError::Invalid(format!(
            "{vat}.byteStride {stride} must be at least the element size {elem} and at most 252"
        )));
    }
    if acc_offset % csize != 0 {
        return Err(GltfError::Invalid(format!(
            "{at}.byteOffset {acc_offset} is not a multiple of the component size {csize}"
        )));
    }
    let start =
        view_offset.checked_add(acc_offset).ok_or_else(|| GltfError::Invalid(format!("{at}.byteOffset overflows")))?;
    if count > 0 {
        let last_end = (count - 1)
            .checked_mul(stride)
            .and_then(|x| x.checked_add(start))
            .and_then(|x| x.checked_add(elem))
            .ok_or_else(|| GltfError::Invalid(format!("{at}: count {count} x stride {stride} overflows")))?;
        if last_end > view_end {
            return Err(GltfError::Invalid(format!(
                "{at}: {count} elements of {elem} bytes, {stride} apart, from byte {acc_offset} of {vat} end at byte {}, past the view's {view_len} bytes",
                last_end - view_offset,
            )));
        }
    }
    Ok(Layout {
        bytes: buffer,
        offset: start as usize,
        stride: stride as usize,
        count: count as usize,
        components: component_count(ty) as usize,
        component,
        normalized: acc.normalized,
        sparse,
    })
}

/// A sparse accessor's substitutions, checked: at most `count` of them, indices strictly
/// increasing and below `count`.
#[allow(clippy::too_many_arguments)]
fn sparse_of<'a>(
    root: &Root,
    buffers: &'a [Vec<u8>],
    sp: &::gltf::json::accessor::sparse::Sparse,
    count: u64,
    component: ComponentType,
    ty: Type,
    normalized: bool,
    at: &str,
) -> Result<(Vec<u32>, Box<Layout<'a>>), GltfError> {
    let n = sp.count.0;
    if n == 0 || n > count {
        return Err(GltfError::Invalid(format!("{at}.sparse.count {n} must be 1 to the accessor's count {count}")));
    }
    let ic = match sp.indices.component_type {
        Checked::Valid(c) if matches!(c.0, ComponentType::U8 | ComponentType::U16 | ComponentType::U32) => c.0,
        _ => return Err(GltfError::Invalid(format!("{at}.sparse.indices.componentType must be an unsigned integer"))),
    };
    let isize = component_size(ic);
    let iat = format!("{at}.sparse.indices");
    let (ib, istart) = packed(root, buffers, sp.indices.buffer_view.value(), sp.indices.byte_offset.0, n, isize, &iat)?;
    let index_layout = Layout {
        bytes: ib,
        offset: istart,
        stride: isize as usize,
        count: n as usize,
        components: 1,
        component: ic,
        normalized: false,
        sparse: None,
    };
    let indices: Vec<u32> = (0..n as usize).map(|j| index_layout.get(j, 0) as u32).collect();
    if let Some(j) = (0..indices.len()).find(|&j| indices[j] as u64 >= count || (j > 0 && indices[j] <= indices[j - 1]))
    {
        return Err(GltfError::Invalid(format!(
            "{iat}: index {} (entry {j}) is not below the count {count} and above the one before it",
            indices[j]
        )));
    }
    let elem = component_size(component) * component_count(ty);
    let vat = format!("{at}.sparse.values");
    let (vb, vstart) = packed(root, buffers, sp.values.buffer_view.value(), sp.values.byte_offset.0, n, elem, &vat)?;
    let values = Layout {
        bytes: vb,
        offset: vstart,
        stride: elem as usize,
        count: n as usize,
        components: component_count(ty) as usize,
        component,
        normalized,
        sparse: None,
    };
    Ok((indices, Box::new(values)))
}

impl Layout<'_> {
    /// Component `k` of element `i` as f64, normalised as the accessor says (glTF 3.11).
    fn get(&self, i: usize, k: usize) -> f64 {
        if self.bytes.is_empty() {
            return 0.0;
        }
        let size = component_size(self.component) as usize;
        let at = self.offset + i * self.stride + k * size;
        let b = &self.bytes[at..at + size];
        let n = self.normalized;
        match self.component {
            ComponentType::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            ComponentType::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            ComponentType::U8 if n => b[0] as f64 / 255.0,
            ComponentType::U8 => b[0] as f64,
            ComponentType::I8 if n => (b[0] as i8 as f64 / 127.0).max(-1.0),
            ComponentType::I8 => b[0] as i8 as f64,
            ComponentType::U16 => {
                let v = u16::from_le_bytes([b[0], b[1]]) as f64;
                if n {
                    v / 65535.0
                } else {
                    v
                }
            }
            ComponentType::I16 => {
                let v = i16::from_le_bytes([b[0], b[1]]) as f64;
                if n {
                    (v / 32767.0).max(-1.0)
                } else {
                    v
                }
            }
        }
    }
}

/// Reads accessor `index` as `N`-vectors of f32. A VEC3 read as `N = 4` gets w = 1 (colours).
pub fn read_vectors<const N: usize>(
    root: &Root,
    buffers: &[Vec<u8>],
    index: u32,
    expect: &Expect,
) -> Result<Vec<[f32; N]>, GltfError> {
    let l = layout(root, buffers, index, expect)?;
    let mut out = Vec::with_capacity(l.count);
    for i in 0..l.count {
        let mut v = [1.0f32; N];
        for (k, c) in v.iter_mut().enumerate().take(l.components.min(N)) {
            *c = l.get(i, k) as f32;
        }
        out.push(v);
    }
    if let Some((indices, values)) = &l.sparse {
        for (j, &i) in indices.iter().enumerate() {
            for (k, c) in out[i as usize].iter_mut().enumerate().take(l.components.min(N)) {
                *c = values.get(j, k) as f32;
            }
        }
    }
    Ok(out)
}

/// Reads an index accessor (SCALAR of UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT).
pub fn read_indices(root: &Root, buffers: &[Vec<u8>], index: u32) -> Result<Vec<u32>, GltfError> {
    let expect =
        Expect { types: &[Type::Scalar], components: &[ComponentType::U8, ComponentType::U16, ComponentType::U32] };
    let mut l = layout(root, buffers, index, &expect)?;
    if l.normalized {
        return Err(GltfError::Invalid(format!("accessors[{index}]: index accessors must not be normalized")));
    }
    l.normalized = false;
    let mut out: Vec<u32> = (0..l.count).map(|i| l.get(i, 0) as u32).collect();
    if let Some((indices, values)) = &l.sparse {
        for (j, &i) in indices.iter().enumerate() {
            out[i as usize] = values.get(j, 0) as u32;
        }
    }
    Ok(out)
}
