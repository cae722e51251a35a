//! The materials packed for the GPU, and the CPU twin of the shaders' texture sampling
//! (`renderer/glsl/material.glsl`): the same tables, read the same way.
//!
//! Every texture's every level lies in one texel table, described by a level table, so any
//! number of textures of any sizes bind as three storage buffers on any Vulkan device, and the
//! twin reads exactly the texels the GPU reads. Filtering follows Vulkan's rules (texel centres
//! at half-integers, sRGB decoded before filtering, mip level from the level of detail); the
//! level of detail comes from `footprint_lod`, a formula both sides evaluate from the same
//! inputs instead of the rasteriser's derivatives, which the twin does not have.

use bytemuck::{Pod, Zeroable};
use glam::{Vec2, Vec3, Vec4};

use crate::scene::material::image::srgb_to_linear;
use crate::scene::material::{Materials, MipFilter, Wrap};

/// `GpuMaterial::flags`: wrap S (bits 0-1) and T (2-3) as `Wrap`, magnification linear (4),
/// minification linear (5), mip filter (6-7: none, nearest, linear), alpha tested (8).
pub mod flag {
    pub const WRAP_T_SHIFT: u32 = 2;
    pub const MAG_LINEAR: u32 = 1 << 4;
    pub const MIN_LINEAR: u32 = 1 << 5;
    pub const MIP_SHIFT: u32 = 6;
    pub const ALPHA_TESTED: u32 = 1 << 8;
}

/// One material as the shaders read it (`Material` in material.glsl, 48 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct GpuMaterial {
    /// The base colour texture's level 0 in the level table; `level_count` 0: no texture.
    pub first_level: u32,
    pub level_count: u32,
    pub flags: u32,
    pub alpha_cutoff: f32,
    /// Emitted radiance (rgb, the renderer's unit), before the emissive texture; w unused.
    pub emissive: [f32; 4],
    /// The emissive texture's level 0 and levels (0: none).
    pub emissive_first_level: u32,
    pub emissive_level_count: u32,
    pub pad: [u32; 2],
}

/// A texture as one lookup reads it: its levels in the level table and the sampler's flags.
#[derive(Debug, Clone, Copy)]
struct TextureRef {
    first_level: u32,
    level_count: u32,
    flags: u32,
}

/// One mip level (`TextureLevel` in material.glsl).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct GpuLevel {
    /// Its first texel in the texel table.
    pub offset: u32,
    pub width: u32,
    pub height: u32,
    pub pad: u32,
}

/// Entries of the sRGB decode table at the start of the texel table.
pub const SRGB_TABLE_LEN: usize = 256;

/// What the shaders bind: materials, levels, texels.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MaterialTables {
    pub materials: Vec<GpuMaterial>,
    pub levels: Vec<GpuLevel>,
    pub texels: Vec<u32>,
}

fn wrap_bits(w: Wrap) -> u32 {
    match w {
        Wrap::Repeat => 0,
        Wrap::ClampToEdge => 1,
        Wrap::MirroredRepeat => 2,
    }
}

impl MaterialTables {
    /// The three tables. `headers` and `texels` give the same parts one at a time.
    pub fn new(m: &Materials) -> Self {
        let (materials, levels) = Self::headers(m);
        MaterialTables { materials, levels, texels: Self::texels(m) }
    }

    /// The sRGB decode table (`SRGB_TABLE_LEN` floats' bits), then every texture's every
    /// level in the order `headers` places them.
    pub fn texels(m: &Materials) -> Vec<u32> {
        let mut texels = Vec::with_capacity(SRGB_TABLE_LEN + (m.texture_bytes() / 4) as usize);
        texels.extend((0..=255u8).map(|c| srgb_to_linear(c).to_bits()));
        for l in m.textures.iter().flat_map(|t| &t.levels) {
            texels.extend_from_slice(&l.texels);
        }
        texels
    }

    /// The material and level tables (small: no texels).
    pub fn headers(m: &Materials) -> (Vec<GpuMaterial>, Vec<GpuLevel>) {
        let mut t = MaterialTables::default();
        let mut first_level = Vec::with_capacity(m.textures.len());
        let mut offset = SRGB_TABLE_LEN as u32;
        for tex in &m.textures {
            first_level.push(t.levels.len() as u32);
            for l in &tex.levels {
                t.levels.push(GpuLevel { offset, width: l.width, height: l.height, pad: 0 });
                offset += l.texels.len() as u32;
            }
        }
        for mat in &m.materials {
            let s = &mat.sampler;
            let mip = match s.mip {
                MipFilter::None => 0,
                MipFilter::Nearest => 1,
                MipFilter::Linear => 2,
            };
            let mut flags = wrap_bits(s.wrap_s) | wrap_bits(s.wrap_t) << flag::WRAP_T_SHIFT | mip << flag::MIP_SHIFT;
            if s.mag_linear {
                flags |= flag::MAG_LINEAR;
            }
            if s.min_linear {
                flags |= flag::MIN_LINEAR;
            }
            let cutoff = mat.alpha.cutoff();
            if cutoff.is_some() {
                flags |= flag::ALPHA_TESTED;
            }
            let levels = |texture: Option<usize>| match texture {
                Some(i) => (first_level[i], m.textures[i].levels.len() as u32),
                None => (0, 0),
            };
            let ((first, count), (emissive_first, emissive_count)) =
                (levels(mat.texture), levels(mat.emissive_texture));
            t.materials.push(GpuMaterial {
                first_level: first,
                level_count: count,
                flags,
                alpha_cutoff: cutoff.unwrap_or(0.0),
                emissive: Vec3::from(mat.emissive).extend(0.0).to_array(),
                emissive_first_level: emissive_first,
                emissive_level_count: emissive_count,
                pad: [0; 2],
            });
        }
        (t.materials, t.levels)
    }

    /// The material's base colour texture at `uv` (linear RGB, alpha), or white where it has
    /// none. `uv_lod` is the level of detail in texture-coordinate units
    /// (`footprint_lod` of `SceneGeometry::uv_density_log2`): each texture adds its size.
    pub fn sample(&self, material: u32, uv: Vec2, uv_lod: f32) -> Vec4 {
        let Some(m) = self.materials.get(material as usize) else { return Vec4::ONE };
        self.sample_texture(
            TextureRef { first_level: m.first_level, level_count: m.level_count, flags: m.flags },
            uv,
            uv_lod,
        )
    }

    /// The material's emitted radiance at `uv`: its factor times its emissive texture.
    pub fn emission(&self, material: u32, uv: Vec2, uv_lod: f32) -> Vec3 {
        let Some(m) = self.materials.get(material as usize) else { return Vec3::ZERO };
        let factor = Vec4::from(m.emissive).truncate();
        if factor == Vec3::ZERO {
            return Vec3::ZERO;
        }
        let t = TextureRef { first_level: m.emissive_first_level, level_count: m.emissive_level_count, flags: m.flags };
        factor * self.sample_texture(t, uv, uv_lod).truncate()
    }

    /// Whether any material emits.
    pub fn any_emissive(&self) -> bool {
        self.materials.iter().any(|m| m.emissive[..3].iter().any(|c| *c > 0.0))
    }

    fn sample_texture(&self, t: TextureRef, uv: Vec2, uv_lod: f32) -> Vec4 {
        if t.level_count == 0 {
            return Vec4::ONE;
        }
        let base = self.levels[t.first_level as usize];
        let lod = uv_lod + 0.5 * (base.width as f32 * base.height as f32).log2();
        let mip = (t.flags >> flag::MIP_SHIFT) & 3;
        // Magnification at lod <= 0 (or NaN), and level 0 for a sampler without mips.
        if lod.is_nan() || lod <= 0.0 || mip == 0 {
            let linear = if lod > 0.0 { t.flags & flag::MIN_LINEAR != 0 } else { t.flags & flag::MAG_LINEAR != 0 };
            return self.sample_level(t, 0, uv, linear);
        }
        let linear = t.flags & flag::MIN_LINEAR != 0;
        let top = (t.level_count - 1) as f32;
        let lod = lod.min(top);
        if mip == 1 {
            let level = (lod + 0.5).floor().min(top) as u32;
            return self.sample_level(t, level, uv, linear);
        }
        let lo = lod.floor();
        let f = lod - lo;
        let a = self.sample_level(t, lo as u32, uv, linear);
        if f == 0.0 {
            return a;
        }
        let b = self.sample_level(t, (lo as u32 + 1).min(t.level_count - 1), uv, linear);
        a + (b - a) * f
    }

    fn sample_level(&self, m: TextureRef, level: u32, uv: Vec2, linear: bool) -> Vec4 {
        let l = self.levels[(m.first_level + level) as usize];
        let (ws, wt) = (m.flags & 3, (m.flags >> flag::WRAP_T_SHIFT) & 3);
        let texel = |x: i32, y: i32| -> Vec4 {
            let x = wrap(x, l.width as i32, ws);
            let y = wrap(y, l.height as i32, wt);
            decode(&self.texels, self.texels[(l.offset + y as u32 * l.width + x as u32) as usize])
        };
        let (u, v) = (uv.x * l.width as f32, uv.y * l.height as f32);
        if !linear {
            return texel(floor_i32(u), floor_i32(v));
        }
        let (u, v) = (u - 0.5, v - 0.5);
        let (x0, y0) = (floor_i32(u), floor_i32(v));
        let (fx, fy) = (u - u.floor(), v - v.floor());
        let top = texel(x0, y0) + (texel(x0 + 1, y0) - texel(x0, y0)) * fx;
        let bottom = texel(x0, y0 + 1) + (texel(x0 + 1, y0 + 1) - texel(x0, y0 + 1)) * fx;
        top + (bottom - top) * fy
    }

    /// Whether the surface is there at this alpha (always, unless the material tests alpha).
    pub fn covers(&self, material: u32, alpha: f32) -> bool {
        match self.materials.get(material as usize) {
            Some(m) if m.flags & flag::ALPHA_TESTED != 0 => alpha >= m.alpha_cutoff,
            _ => true,
        }
    }

    pub fn alpha_tested(&self, material: u32) -> bool {
        self.materials.get(material as usize).is_some_and(|m| m.flags & flag::ALPHA_TESTED != 0)
    }

    /// Whether the material has a base colour texture.
    pub fn textured(&self, material: u32) -> bool {
        self.materials.get(material as usize).is_some_and(|m| m.level_count > 0)
    }
}

/// A coordinate, far outside any texture (or NaN), as an integer that wraps and clamps sanely.
fn floor_i32(x: f32) -> i32 {
    if x.is_nan() {
        0
    } else {
        x.floor().clamp(-(1 << 30) as f32, (1 << 30) as f32) as i32
    }
}

/// Vulkan's address modes: repeat, clamp to edge, mirrored repeat.
fn wrap(i: i32, size: i32, mode: u32) -> i32 {
    match mode {
        1 => i.clamp(0, size - 1),
        2 => {
            let t = i.rem_euclid(2 * size);
            if t >= size {
                2 * size - 1 - t
            } else {
                t
            }
        }
        _ => i.rem_euclid(size),
    }
}

/// Texel to linear RGBA through the decode table at the start of the texel table, as the
/// shaders read it.
fn decode(table: &[u32], texel: u32) -> Vec4 {
    let [r, g, b, a] = texel.to_le_bytes();
    let l = |c: u8| f32::from_bits(table[c as usize]);
    Vec4::new(l(r), l(g), l(b), a as f32 / 255.0)
}

/// The level of detail at a surface point in texture-coordinate units: log2 of the texture
/// coordinates under one pixel's footprint (a texture of W × H texels adds log2 √(W·H)).
/// `density_log2` is the triangle's `SceneGeometry::uv_density_log2` (texture-coordinate units
/// per metre, as log2), `distance` the camera's distance to the point, `pixel_angle` one
/// pixel's angular size (radians) and `cos_view` the cosine between the view ray and the
/// surface normal: a pixel's cone covers distance × angle across, stretched by 1/|cos| along
/// the slope, and the square root of that stretch is the footprint's mean width. The shaders
/// compute the same.
pub fn footprint_lod(density_log2: f32, distance: f32, pixel_angle: f32, cos_view: f32) -> f32 {
    let stretch = cos_view.abs().max(MIN_FOOTPRINT_COS);
    density_log2 + (distance * pixel_angle).log2() - 0.5 * stretch.log2()
}

/// Grazing views stop stretching the footprint here (at about 89.99°).
pub const MIN_FOOTPRINT_COS: f32 = 1.0 / 4096.0;

/// log2 of a triangle's texture-coordinate units per metre: the square root of its area in
/// texture coordinates over its world area. 0 for a triangle of no area in either (its level
/// of detail then only follows the footprint). Both twins read the value this gives.
pub fn uv_density_log2(world: [Vec3; 3], uv: [Vec2; 3]) -> f32 {
    let (a, b, c) = (world[0].as_dvec3(), world[1].as_dvec3(), world[2].as_dvec3());
    let world_area = 0.5 * (b - a).cross(c - a).length();
    let (p, q, r) = (uv[0].as_dvec2(), uv[1].as_dvec2(), uv[2].as_dvec2());
    let uv_area = 0.5 * (q - p).perp_dot(r - p).abs();
    let usable = |a: f64| a.is_finite() && a > 0.0;
    if !usable(world_area) || !usable(uv_area) {
        return 0.0;
    }
    (0.5 * (uv_area / world_area).log2()).clamp(-64.0, 64.0) as f32
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use crate::scene::material::sampling::*;
    use crate::scene::material::{image, AlphaMode, Material, Sampler, Texture, TextureLevel};

    fn two_by_one() -> Materials {
        // Red and blue texels, sRGB 255.
        let level = TextureLevel { width: 2, height: 1, texels: vec![0xFF00_00FF, 0xFFFF_0000] };
        let texture = Arc::new(Texture { name: "t".into(), levels: image::mip_chain(level) });
        let mut m = Materials::default();
        let mat = Material {
            name: "m".into(),
            texture: Some(0),
            sampler: Sampler { wrap_s: Wrap::ClampToEdge, ..Sampler::default() },
            alpha: AlphaMode::Mask { cutoff: 0.5 },
            ..Material::plain()
        };
        m.append(&[mat], &[texture]);
        m
    }

    #[test]
    fn bilinear_between_texel_centres_and_clamped_at_the_edge() {
        let t = MaterialTables::new(&two_by_one());
        // Levels of detail in texture-coordinate units: a 2x1 texture adds 0.5.
        let at = |u: f32| t.sample(1, Vec2::new(u, 0.5), -1.0);
        assert!((at(0.25) - Vec4::new(1.0, 0.0, 0.0, 1.0)).length() < 1e-6);
        assert!((at(0.5) - Vec4::new(0.5, 0.0, 0.5, 1.0)).length() < 1e-6);
        // Clamp to edge: beyond the right edge it stays blue.
        assert!((at(1.7) - Vec4::new(0.0, 0.0, 1.0, 1.0)).length() < 1e-6);
        // Level 1 (1x1) is the linear mean; lod 0.5 blends levels 0 and 1 halfway.
        let mean = t.sample(1, Vec2::new(0.25, 0.5), 0.5);
        assert!((mean.x - 0.5).abs() < 0.01 && (mean.z - 0.5).abs() < 0.01, "{mean}");
        let half = t.sample(1, Vec2::new(0.25, 0.5), 0.0);
        assert!((half.x - 0.75).abs() < 0.01, "{half}");
        // Material 0 (plain) is white; the mask is at 0.5.
        assert_eq!(t.sample(0, Vec2::ZERO, 0.0), Vec4::ONE);
        assert!(t.covers(1, 0.5) && !t.covers(1, 0.49) && t.covers(0, 0.0));
    }

    #[test]
    fn repeat_and_mirror_wrap_as_vulkan_does() {
        assert_eq!((wrap(-1, 4, 0), wrap(4, 4, 0), wrap(-1, 4, 1), wrap(4, 4, 2), wrap(-1, 4, 2)), (3, 0, 0, 3, 0));
        // Mirrored: 0 1 2 3 3 2 1 0 0 1 ...
        assert_eq!(wrap(9, 4, 2), 1);
    }

    #[test]
    fn footprint_lod_grows_with_distance_and_slope() {
        let near = footprint_lod(8.0, 1.0, 1.0 / 256.0, 1.0);
        assert!(near.abs() < 1e-6, "256 texels a metre, a 1/256 m pixel: level 0, got {near}");
        assert!((footprint_lod(8.0, 4.0, 1.0 / 256.0, 1.0) - 2.0).abs() < 1e-6);
        assert!((footprint_lod(8.0, 1.0, 1.0 / 256.0, 0.25) - 1.0).abs() < 1e-6);
        let d = uv_density_log2([Vec3::ZERO, Vec3::X, Vec3::Y * 4.0], [Vec2::ZERO, Vec2::X, Vec2::Y]);
        assert!((d + 1.0).abs() < 1e-6, "half a texture coordinate a metre: {d}");
    }
}
