//! Sky light and sun passes (the sky itself is in `sky.rs`): each adds one effect to the HDR
//! image, so the graph can drop any of them (the sun below the horizon drops sun shading) and
//! the profile times each. Each has its own typed push constants.

pub mod emission;

use std::sync::Arc;

use ash::vk;
use bytemuck::{Pod, Zeroable};

use crate::gpu::pipeline::{Blend, GraphicsDesc};
use crate::gpu::shaders;
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};
use crate::renderer;
use crate::renderer::frame::compute_pass::{self, Dispatch};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::copy;
use crate::renderer::frame::formats::HDR_FORMAT;
use crate::renderer::frame::persistent;
use crate::renderer::frame::pipeline_cache::{presentable_pipeline, PipelineCache};
use crate::renderer::gbuffer::Gbuffer;
use crate::renderer::sky;
use crate::renderer::sky_light;
use crate::scene::Scene;

/// Mirrors the push constants of `src/renderer/lighting/ambient_light.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct AmbientLightConstants {
    /// Scene-space east and north (xyz): normals go into the SH's east-north-up frame.
    pub east: [f32; 4],
    pub north: [f32; 4],
    pub size: [u32; 4],
}

/// Mirrors the push constants of `src/renderer/lighting/sun_shading.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct SunShadingConstants {
    /// Unit vector towards the sun, scene space (xyz).
    pub sun_direction: [f32; 4],
    /// E_sun / pi in the renderer's unit (rgb).
    pub sun_colour: [f32; 4],
    pub size: [u32; 4],
}

/// Mirrors the push constants of `src/renderer/frame/clear_image.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct ClearImageConstants {
    pub size: [u32; 4],
}

/// Mirrors the push constants of `src/renderer/lighting/tonemap.frag`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct TonemapConstants {
    /// x: the scale applied to HDR radiance before the tone curve.
    pub exposure: [f32; 4],
    pub size: [u32; 4],
}

/// What a rendering's lighting takes from another rendering of the same scene in the graph
/// (AR's with and without the virtual objects: the same sun, sky and G-buffer).
#[derive(Debug, Clone, Copy, Default)]
pub struct LightingShare {
    /// The other rendering's sky, read instead of computing one (`sky::add`).
    pub sky: Option<sky::SkyIds>,
    /// Keep a copy of the HDR image once the sky and sky light are in it, before the sun:
    /// what another rendering lit by the same unoccluded sky light starts from.
    pub keep_sky_lit: bool,
    /// Start from the other rendering's kept copy (`keep_sky_lit`) instead of drawing the sky
    /// and sky light: where the sky light is unoccluded and the G-buffer is shared, it is the
    /// same on every pixel.
    pub sky_lit: Option<ResourceId>,
}

/// The HDR image and what else the lighting declared.
pub struct Lit {
    pub hdr: ResourceId,
    pub sky: sky::SkyIds,
    /// The sky's parameters for the executor to upload (none where the sky is shared).
    pub params: Option<sky::SkyParams>,
    pub outputs: sky_light::SkyLightOutputs,
    /// The copy `LightingShare::keep_sky_lit` asked for.
    pub sky_lit: Option<ResourceId>,
}

/// Declares the HDR image and the passes that fill it: sky, sky light, sun (through
/// `visibility`), taking from another rendering what `share` says.
#[allow(clippy::too_many_arguments)]
pub fn add(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    gb: &Gbuffer,
    visibility: ResourceId,
    sky_light: Option<&sky_light::SkyLightIds>,
    reuse: &renderer::Reuse,
    imports: &mut persistent::Imports,
    share: LightingShare,
) -> Lit {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let l = &scene.lighting;
    let (hdr, sky, params, outputs, sky_lit) = match (share.sky_lit, share.sky) {
        (Some(start), Some(sky)) if sky_light.is_none() => (start, sky, None, Default::default(), None),
        _ => {
            let hdr = g.image("hdr", w, h, HDR_FORMAT);
            let (sky, params) = sky::add(g, scene, pipes, gb, hdr, reuse, imports, share.sky);
            let mut outputs = sky_light::SkyLightOutputs::default();
            if let Some(ids) = sky_light {
                outputs = sky_light::add(g, scene, pipes, gb, ids, (sky.params, sky.sh), hdr, reuse);
            } else {
                add_unoccluded(g, scene, pipes, gb, hdr, sky.sh);
            }
            let sky_lit = share.keep_sky_lit.then(|| {
                let kept = g.image("sky-lit", w, h, HDR_FORMAT);
                copy::add_image_copy(g, "sky-lit", Effect::SkyLight, (hdr, kept));
                kept
            });
            (hdr, sky, params, outputs, sky_lit)
        }
    };

    let sun = SunShadingConstants {
        sun_direction: l.sun_direction.0.extend(0.0).to_array(),
        sun_colour: l.sun_colour.extend(0.0).to_array(),
        size: [w, h, 0, 0],
    };
    compute_pass::add(
        g,
        "sun-shading",
        Effect::SunShading,
        pipes.and_then(|p| p.compute("sun-shading", shaders::LIGHTING_SUN_SHADING_COMP)),
        &[
            (gb.normal, Access::ComputeRead),
            (gb.albedo, Access::ComputeRead),
            (hdr, Access::ComputeReadWrite),
            (visibility, Access::ComputeRead),
        ],
        sun,
        Dispatch::Grid(w, h),
    );
    Lit { hdr, sky, params, outputs, sky_lit }
}

/// Sky light from the SH irradiance at each pixel's normal, unoccluded.
fn add_unoccluded(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    gb: &Gbuffer,
    hdr: ResourceId,
    sky_sh: ResourceId,
) {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let (east, north) = scene.lighting.east_north();
    let ambient = AmbientLightConstants {
        east: east.extend(0.0).to_array(),
        north: north.extend(0.0).to_array(),
        size: [w, h, 0, 0],
    };
    compute_pass::add(
        g,
        "ambient-light",
        Effect::SkyLight,
        pipes.and_then(|p| p.compute("ambient-light", shaders::LIGHTING_AMBIENT_LIGHT_COMP)),
        &[
            (gb.normal, Access::ComputeRead),
            (gb.albedo, Access::ComputeRead),
            (hdr, Access::ComputeReadWrite),
            (sky_sh, Access::ComputeUniform),
        ],
        ambient,
        Dispatch::Grid(w, h),
    );
}

/// Tone mapping into the 8-bit sRGB image: the frame's final pass, a full-screen triangle
/// whose fragments write the presentable image (item 2 of the AR issue: graphics passes for
/// what ends a frame).
pub fn add_tonemap(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    hdr: ResourceId,
) -> ResourceId {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let format = vk::Format::R8G8B8A8_UNORM;
    let ldr = g.image("ldr", w, h, format);
    add_tonemap_into(g, scene, pipes, hdr, (ldr, format, (w, h)));
    ldr
}

/// The tone map drawn into `target` (`format`, `extent`: a window's image, say), its pixel
/// (x, y) from the frame's. Where the target is larger than the frame (a window resized under
/// it), the rest is cleared to black.
pub fn add_tonemap_into(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    hdr: ResourceId,
    (target, format, extent): (ResourceId, vk::Format, (u32, u32)),
) {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let constants = TonemapConstants { exposure: [scene.lighting.exposure_scale, 0.0, 0.0, 0.0], size: [w, h, 0, 0] };
    let pass = g
        .pass("tonemap", Effect::Composition)
        .note("raster: one fragment a pixel")
        .reads(hdr, Access::FragmentStorageRead)
        .writes(target, Access::ColorAttachmentWrite);
    let Some(name) = presentable_pipeline(pipes, ("tonemap", "tonemap-bgra"), format, "the tone map") else {
        return;
    };
    let formats = [format];
    let desc = GraphicsDesc::colour_only(&formats, Blend::Replace);
    let Some(pipeline) =
        pipes.and_then(|p| p.graphics(name, shaders::SKY_FULLSCREEN_VERT, Some(shaders::LIGHTING_TONEMAP_FRAG), &desc))
    else {
        return;
    };
    let covered = (w.min(extent.0), h.min(extent.1));
    // Every pixel is drawn where the frame covers the target.
    let load = if covered == extent { vk::AttachmentLoadOp::DONT_CARE } else { vk::AttachmentLoadOp::CLEAR };
    pass.record(move |ctx| {
        let whole = vk::Extent2D { width: extent.0, height: extent.1 };
        let rect = vk::Extent2D { width: covered.0, height: covered.1 };
        ctx.begin_colour(target, load, whole, rect.into());
        let bindings = [(0, ctx.bound(hdr, Access::FragmentStorageRead))];
        ctx.draw_fullscreen_and_end_rendering(&pipeline, &bindings, &constants);
    });
}
