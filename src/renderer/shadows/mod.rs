//! Shadow techniques: each is a set of passes with effect *shadows* that writes one thing, the
//! `visibility` image (the fraction of the sun each pixel's surface point sees, 0..1), which
//! `sun-shading` multiplies in and the `visibility` AOV reads back. One file per technique.
//!
//! Every frame first declares `visibility-facing` (the sun-facing test alone, no occluders);
//! a technique's last pass writes the same image again. When the scene calls for shadows the
//! graph keeps the technique and drops the facing pass ("replaced by ..."); when it does not
//! (sun below the horizon, no casters, no visible receivers) it drops the technique's passes
//! and the facing pass is what the frame uses, so nothing downstream has to know.

pub mod alpha_rule;
pub mod facing;
pub mod maps;
pub mod projection;
pub mod truth;
pub mod volumes;

use std::sync::Arc;

use crate::graph::{EffectPolicy, GraphBuilder, ResourceId};
use crate::renderer;
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::formats::VISIBILITY_FORMAT;
use crate::renderer::frame::persistent;
use crate::renderer::frame::pipeline_cache::PipelineCache;
use crate::renderer::frame::readback;
use crate::renderer::gbuffer;
use crate::renderer::gbuffer::Gbuffer;
use crate::scene::geometry;
use crate::scene::{Scene, ShadowTechnique};

/// What the technique adds to the frame beyond its passes.
#[derive(Default)]
pub struct ShadowPlan {
    pub uploads: Vec<(ResourceId, Vec<u8>)>,
    pub readbacks: Vec<readback::Readback>,
}

/// Declares the visibility image and the passes that fill it; returns the image. Scene
/// buffers a technique imports are pushed onto `imports`.
pub fn add(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    gb: &Gbuffer,
    geometry: &gbuffer::GeometryIds,
    imports: &mut persistent::Imports,
    captures: renderer::Captures,
) -> (ResourceId, ShadowPlan) {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let visibility = g.image("visibility", w, h, VISIBILITY_FORMAT);
    facing::add(g, scene, pipes, gb, visibility);
    let mut plan = ShadowPlan::default();
    match scene.file.shadows.technique {
        ShadowTechnique::None => {}
        ShadowTechnique::Volumes => {
            let v = volumes::add(g, scene, pipes, gb, visibility, imports, captures);
            plan.uploads.push(v.upload);
            plan.readbacks.extend(v.readbacks);
        }
        ShadowTechnique::Projection | ShadowTechnique::ProjectionSoft => {
            projection::add(g, scene, pipes, gb, geometry, visibility);
        }
        _ => {
            if let Some(map) = maps::Plan::for_scene(scene) {
                let (uploads, readbacks) =
                    maps::add(g, scene, pipes, maps::MapTargets { gbuffer: gb, geometry, visibility }, map, captures);
                plan.uploads.extend(uploads);
                plan.readbacks.extend(readbacks);
            }
        }
    }
    (visibility, plan)
}

/// Why the scene does not call for shadows, if it does not.
pub fn policy(scene: &Scene, policy: &mut EffectPolicy) {
    use crate::graph::Effect;
    if scene.file.shadows.technique == ShadowTechnique::None {
        policy.disable(Effect::Shadows, "shadows.technique is \"none\"");
    }
    let g = &scene.geometry;
    if !g.objects.iter().any(|o| o.casts_shadows && o.index_count > 0) {
        policy.disable(Effect::Shadows, "no object casts shadows");
    }
    if !g.objects.iter().any(|o| o.receives_shadows && o.index_count > 0 && visible(scene, o)) {
        policy.disable(Effect::Shadows, "no object in view receives shadows");
    }
}

/// Whether any part of an object's bounding box can be in the camera's view.
pub(crate) fn visible(scene: &Scene, object: &geometry::ObjectRange) -> bool {
    let (lo, hi) = scene.geometry.object_bounds(object);
    scene.camera.frustum().intersects_box(lo.as_dvec3(), hi.as_dvec3())
}
