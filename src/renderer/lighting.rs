//! Sky light and sun passes (the sky itself is in `sky.rs`): each adds one effect to the HDR image, so the graph can
//! drop any of them (the sun below the horizon drops sun shading) and the profile times each.

use super::gbuffer::Gbuffer;
use super::image_pass::{self, ImageConstants};
use super::{context::RecordCtx, Pipelines};
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};
use crate::scene::Scene;

pub const HDR_FORMAT: ash::vk::Format = ash::vk::Format::R32G32B32A32_SFLOAT;

/// Declares the HDR image and the passes that fill it: sky, sky light, sun. Returns the HDR
/// image and the sky parameters the executor uploads.
pub fn add(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&std::sync::Arc<Pipelines>>,
    gb: &Gbuffer,
) -> (ResourceId, super::sky::SkyIds, super::sky::SkyParams) {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let l = &scene.lighting;
    let hdr = g.image("hdr", w, h, HDR_FORMAT);
    let (sky, params) = super::sky::add(g, scene, pipes, gb, hdr);

    let (east, north) = l.east_north();
    let mut c = ImageConstants::new(w, h);
    c.a = east.extend(0.0).to_array();
    c.b = north.extend(0.0).to_array();
    image_pass::add(
        g,
        "ambient-light",
        Effect::SkyLight,
        pipes.map(|p| p.ambient_light.clone()),
        &[
            (gb.normal, Access::ComputeRead),
            (gb.albedo, Access::ComputeRead),
            (hdr, Access::ComputeReadWrite),
            (sky.sh, Access::ComputeRead),
        ],
        c,
    );

    let mut c = ImageConstants::new(w, h);
    c.a = l.sun_direction.0.extend(0.0).to_array();
    c.b = l.sun_colour.extend(0.0).to_array();
    image_pass::add(
        g,
        "sun-shading",
        Effect::SunShading,
        pipes.map(|p| p.sun_shading.clone()),
        &[(gb.normal, Access::ComputeRead), (gb.albedo, Access::ComputeRead), (hdr, Access::ComputeReadWrite)],
        c,
    );
    (hdr, sky, params)
}

/// Tone mapping into the 8-bit sRGB image.
pub fn add_tonemap(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&std::sync::Arc<Pipelines>>,
    hdr: ResourceId,
) -> ResourceId {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let ldr = g.image("ldr", w, h, ash::vk::Format::R8G8B8A8_UNORM);
    let mut c = ImageConstants::new(w, h);
    c.a[0] = scene.lighting.exposure_scale;
    image_pass::add(
        g,
        "tonemap",
        Effect::Composition,
        pipes.map(|p| p.tonemap.clone()),
        &[(hdr, Access::ComputeRead), (ldr, Access::ComputeWrite)],
        c,
    );
    ldr
}

/// The visibility AOV when no shadow technique runs.
pub fn add_unshadowed_visibility(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&std::sync::Arc<Pipelines>>,
) -> ResourceId {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let vis = g.image("visibility", w, h, ash::vk::Format::R32_SFLOAT);
    image_pass::add(
        g,
        "visibility-unshadowed",
        Effect::Aov,
        pipes.map(|p| p.visibility_unshadowed.clone()),
        &[(vis, Access::ComputeWrite)],
        ImageConstants::new(w, h),
    );
    vis
}
