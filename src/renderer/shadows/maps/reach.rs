//! Casters beyond a shadow map's reach. The maps cover the view only out to `[shadows]
//! max_distance_m` (the cascades' far split, a single map's depth range), so a caster that
//! the camera sees farther away than that casts nothing, which a user would otherwise find
//! out by looking. Each such caster gets a warning naming it, how far along the view it is and
//! the key to change.

use glam::DVec3;

use crate::scene::Scene;

/// One line per visible caster wholly beyond the reach of the scene's map technique (none for
/// techniques without a map).
pub fn beyond_reach(scene: &Scene) -> Vec<String> {
    let settings = &scene.file.shadows;
    if !settings.technique.uses_map() {
        return Vec::new();
    }
    let (camera, g) = (&scene.camera, &scene.geometry);
    let frustum = camera.frustum();
    let mut out = Vec::new();
    for object in g.objects.iter().filter(|o| o.casts_shadows && o.index_count > 0) {
        let range = object.first_index as usize..(object.first_index + object.index_count) as usize;
        let (mut lo, mut hi) = (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN));
        for &i in &g.indices[range] {
            let p = glam::Vec3::from(g.vertices[i as usize].position).as_dvec3();
            lo = lo.min(p);
            hi = hi.max(p);
        }
        if !frustum.intersects_box(lo, hi) {
            continue;
        }
        // The nearest and farthest the box comes along the view.
        let along = |d: DVec3| (corner_along(lo, hi, d) - camera.position).dot(camera.forward);
        let (nearest, farthest) = (along(-camera.forward), along(camera.forward));
        if nearest > settings.max_distance_m {
            out.push(format!(
                "object '{}' is {:.0} m along the view, beyond the {} shadow map's reach ([shadows] max_distance_m = {}): it casts no shadow; set max_distance_m to at least {:.0}, or technique = \"volumes\" (no limit)",
                object.name,
                nearest,
                settings.technique.name(),
                settings.max_distance_m,
                (farthest * 1.1).ceil()
            ));
        }
    }
    out
}

/// The corner of the box [lo, hi] farthest along `d`.
fn corner_along(lo: DVec3, hi: DVec3, d: DVec3) -> DVec3 {
    DVec3::new(
        if d.x >= 0.0 { hi.x } else { lo.x },
        if d.y >= 0.0 { hi.y } else { lo.y },
        if d.z >= 0.0 { hi.z } else { lo.z },
    )
}
