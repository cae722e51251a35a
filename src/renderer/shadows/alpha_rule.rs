//! The rule for alpha-tested casters under techniques that cannot cut holes. Shadow volumes
//! extrude whole triangles and projection shadows flatten whole triangles, so neither can
//! leave out what a material's alpha test cuts: under them a masked caster (foliage, a fence)
//! casts solid. That is never silent: each such caster gets a warning naming it and the
//! techniques that do cast its holes (every shadow map tests alpha in its depth pass).

use crate::scene::{Scene, ShadowTechnique};

/// One line per shadow-casting object with alpha-tested materials, when the scene's
/// technique casts them solid.
pub fn solid_casters(scene: &Scene) -> Vec<String> {
    let technique = scene.file.shadows.technique;
    if !matches!(technique, ShadowTechnique::Volumes | ShadowTechnique::Projection | ShadowTechnique::ProjectionSoft) {
        return Vec::new();
    }
    let g = &scene.geometry;
    let tables = &g.materials.materials;
    g.objects
        .iter()
        .filter(|o| o.casts_shadows)
        .filter(|o| {
            let range = o.first_index as usize..(o.first_index + o.index_count) as usize;
            g.indices[range].iter().any(|&i| tables[g.vertices[i as usize].material as usize].alpha.cutoff().is_some())
        })
        .map(|o| {
            format!(
                "object '{}' has alpha-tested materials, and {} shadows cannot cut their holes: it casts solid; a shadow-map technique (technique = \"pcf\", \"csm\", ...) casts the holes",
                o.name,
                technique.name()
            )
        })
        .collect()
}
