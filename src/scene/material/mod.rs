//! Materials as the renderer reads them: per material a base-colour texture with its sampler
//! and an alpha mode. The base colour factor and `COLOR_0` are already in each vertex's albedo
//! and alpha; a texture multiplies them. Device-free: the GPU reads the packed tables of
//! `sampling` and the CPU twin samples those same tables with the same code in Rust.

pub mod image;
pub mod sampling;

use std::sync::Arc;

/// How a material's alpha (vertex alpha times texture alpha) is used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AlphaMode {
    /// Alpha is ignored (glTF 2.0, 3.9.4: "the rendered output is fully opaque").
    Opaque,
    /// The surface exists where alpha >= the cutoff and is absent elsewhere: in the camera's
    /// view, in every shadow map and for every ray.
    Mask { cutoff: f32 },
    /// Translucency. daylit's rule: drawn, and casting, where alpha >= 0.5 (as `Mask` at 0.5);
    /// it is not blended. The loader warns once per file.
    Blend,
}

impl AlphaMode {
    /// The cutoff the renderer tests alpha against, if it tests it.
    pub fn cutoff(self) -> Option<f32> {
        match self {
            AlphaMode::Opaque => None,
            AlphaMode::Mask { cutoff } => Some(cutoff),
            AlphaMode::Blend => Some(BLEND_COVERAGE_CUTOFF),
        }
    }
}

/// Where a blended surface counts as there (see `AlphaMode::Blend`).
pub const BLEND_COVERAGE_CUTOFF: f32 = 0.5;

/// Texture coordinate wrapping (glTF sampler `wrapS`, `wrapT`; Vulkan's address modes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Wrap {
    #[default]
    Repeat,
    ClampToEdge,
    MirroredRepeat,
}

/// Which mip levels minification reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MipFilter {
    /// Level 0 only (glTF minFilter NEAREST or LINEAR).
    None,
    Nearest,
    Linear,
}

/// A glTF sampler. With none given, glTF says "repeat wrapping and auto filtering": daylit
/// takes auto as trilinear.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sampler {
    pub wrap_s: Wrap,
    pub wrap_t: Wrap,
    pub mag_linear: bool,
    pub min_linear: bool,
    pub mip: MipFilter,
}

impl Default for Sampler {
    fn default() -> Self {
        Sampler {
            wrap_s: Wrap::Repeat,
            wrap_t: Wrap::Repeat,
            mag_linear: true,
            min_linear: true,
            mip: MipFilter::Linear,
        }
    }
}

/// One mip level: texels as RGBA8, RGB sRGB-encoded and alpha linear (glTF 2.0, 3.9.2), row
/// by row from the image's top, packed `r | g << 8 | b << 16 | a << 24`.
#[derive(Debug, Clone, PartialEq)]
pub struct TextureLevel {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<u32>,
}

/// A decoded image with its whole mip chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    /// What messages call it: the file and image it came from.
    pub name: String,
    pub levels: Vec<TextureLevel>,
}

impl Texture {
    pub fn bytes(&self) -> u64 {
        self.levels.iter().map(|l| 4 * l.texels.len() as u64).sum()
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    pub name: String,
    /// The base colour texture: an index into the owning list's textures.
    pub texture: Option<usize>,
    pub sampler: Sampler,
    pub alpha: AlphaMode,
    /// Emitted radiance (linear RGB, the renderer's kcd/m²) before the emissive texture.
    pub emissive: [f32; 3],
    /// The emissive texture (same coordinates and sampler as the base colour's).
    pub emissive_texture: Option<usize>,
}

impl Material {
    /// No texture, opaque: what generated meshes and untextured files use.
    pub fn plain() -> Self {
        Material {
            name: "plain".into(),
            texture: None,
            sampler: Sampler::default(),
            alpha: AlphaMode::Opaque,
            emissive: [0.0; 3],
            emissive_texture: None,
        }
    }

    /// Whether drawing it needs its texture or an alpha test (a plain material needs neither).
    pub fn is_sampled(&self) -> bool {
        self.texture.is_some() || self.alpha != AlphaMode::Opaque || self.emits()
    }

    pub fn emits(&self) -> bool {
        self.emissive.iter().any(|c| *c > 0.0)
    }
}

/// The scene's materials (0 is always `Material::plain`) and the textures they sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Materials {
    pub materials: Vec<Material>,
    pub textures: Vec<Arc<Texture>>,
}

impl Default for Materials {
    fn default() -> Self {
        Materials { materials: vec![Material::plain()], textures: Vec::new() }
    }
}

impl Materials {
    /// Appends a mesh's own materials and textures; returns the index its material 0 gets.
    /// A texture already in the list (the same `Arc`) is shared, not copied.
    pub fn append(&mut self, materials: &[Material], textures: &[Arc<Texture>]) -> u32 {
        let remap: Vec<usize> = textures
            .iter()
            .map(|t| match self.textures.iter().position(|s| Arc::ptr_eq(s, t)) {
                Some(i) => i,
                None => {
                    self.textures.push(t.clone());
                    self.textures.len() - 1
                }
            })
            .collect();
        let first = self.materials.len() as u32;
        for m in materials {
            let mut m = m.clone();
            m.texture = m.texture.and_then(|t| remap.get(t).copied());
            m.emissive_texture = m.emissive_texture.and_then(|t| remap.get(t).copied());
            self.materials.push(m);
        }
        first
    }

    /// Whether any material samples a texture or tests alpha: the G-buffer and shadow depth
    /// passes switch to their textured pipelines only then.
    pub fn any_sampled(&self) -> bool {
        self.materials.iter().any(Material::is_sampled)
    }

    /// Whether any material emits light (the frame then adds an emission pass).
    pub fn any_emissive(&self) -> bool {
        self.materials.iter().any(Material::emits)
    }

    /// Whether any material cuts holes by alpha.
    pub fn any_alpha_tested(&self) -> bool {
        self.materials.iter().any(|m| m.alpha.cutoff().is_some())
    }

    /// Bytes of every texture's texels, mips included.
    pub fn texture_bytes(&self) -> u64 {
        self.textures.iter().map(|t| t.bytes()).sum()
    }
}
