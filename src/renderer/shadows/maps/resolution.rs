//! Whether a shadow map can resolve the scene's casters where the camera sees their shadows.
//!
//! A map's texel is a square of the world seen from the sun; a caster narrower than a texel
//! casts texel-sized blocks of false shadow, or none, and no filter or bias brings it back. So
//! before the first frame the renderer measures the casters in view (each connected part of a
//! caster's mesh, its width the middle of its three extents along its own faces' normals: a
//! bar's or a wire's thickness, a wall's height) and compares the thinnest near the camera, or
//! the stated `shadows.resolve_m`, with the texel of the map or cascade that shades it.

use std::collections::HashMap;

use glam::{DVec3, Vec3};

use crate::renderer::shadows::maps::frame::fitted;
use crate::renderer::shadows::maps::twin::frusta::Fitted;
use crate::renderer::shadows::maps::Plan;
use crate::scene::{Scene, ShadowTechnique};

/// A connected part of a caster's mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct CasterPart {
    pub object: String,
    /// The middle of its extents along its faces' normals (metres).
    pub width_m: f64,
    /// Distance from the camera to its bounding box (metres).
    pub distance_m: f64,
}

/// A map or cascade: the view distances it covers and its texel in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapTexel {
    pub from_m: f64,
    pub to_m: f64,
    pub texel_m: f64,
}

/// The texel of each map (one, or one a cascade) of the scene's technique; empty for a
/// technique that renders no map.
pub fn map_texels(scene: &Scene) -> Vec<MapTexel> {
    let Some(plan) = Plan::for_scene(scene) else { return Vec::new() };
    texels_of(&fitted(scene, &plan), scene.file.shadows.resolution)
}

/// The texels of fitted maps of `resolution` texels a side.
pub fn texels_of(fit: &Fitted, resolution: u32) -> Vec<MapTexel> {
    fit.cascades
        .iter()
        .enumerate()
        .map(|(c, f)| MapTexel {
            from_m: fit.splits.get(c).copied().unwrap_or(0.0),
            to_m: fit.splits.get(c + 1).copied().unwrap_or(f64::INFINITY),
            texel_m: f.texel_m(resolution),
        })
        .collect()
}

/// The casters' connected parts in front of the camera, within the shadows' reach. Parts are
/// joined through shared vertex positions, so a box whose faces carry their own vertices is
/// one part. A flat part (a sheet: one normal) has no width to measure and is left out.
pub fn caster_parts(scene: &Scene) -> Vec<CasterPart> {
    let g = &scene.geometry;
    let cam = &scene.camera;
    let reach = scene.file.shadows.max_distance_m;
    let mut out = Vec::new();
    for o in g.objects.iter().filter(|o| o.casts_shadows && o.index_count > 0) {
        let tris = &g.indices[o.first_index as usize..(o.first_index + o.index_count) as usize];
        let position = |i: u32| Vec3::from(g.vertices[i as usize].position);
        // Union-find over triangles, joined where they share a vertex position.
        let n = tris.len() / 3;
        let mut parent: Vec<usize> = (0..n).collect();
        fn root(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        let mut first_at: HashMap<[u32; 3], usize> = HashMap::new();
        for t in 0..n {
            for k in 0..3 {
                let key = position(tris[3 * t + k]).to_array().map(f32::to_bits);
                let other = *first_at.entry(key).or_insert(t);
                let (a, b) = (root(&mut parent, t), root(&mut parent, other));
                parent[a] = b;
            }
        }
        let mut parts: HashMap<usize, Vec<usize>> = HashMap::new();
        for t in 0..n {
            let r = root(&mut parent, t);
            parts.entry(r).or_default().push(t);
        }
        for triangles in parts.values() {
            let points: Vec<DVec3> = triangles
                .iter()
                .flat_map(|&t| (0..3).map(move |k| tris[3 * t + k]))
                .map(|i| position(i).as_dvec3())
                .collect();
            let (lo, hi) = points.iter().fold((DVec3::MAX, DVec3::MIN), |(l, h), p| (l.min(*p), h.max(*p)));
            let nearest = cam.position.clamp(lo, hi);
            let distance = (nearest - cam.position).length();
            let centre = 0.5 * (lo + hi);
            let in_front = (centre - cam.position).dot(cam.forward) > -0.5 * (hi - lo).length();
            if distance > reach || !in_front {
                continue;
            }
            let Some(width) = part_width(triangles.iter().map(|&t| t as u32), tris, g, &points) else { continue };
            out.push(CasterPart { object: o.name.clone(), width_m: width, distance_m: distance });
        }
    }
    out
}

/// The middle of a part's extents along up to 32 of its faces' distinct normal directions
/// (n and -n alike); None for a part with fewer than two directions (flat).
fn part_width(
    triangles: impl Iterator<Item = u32>,
    tris: &[u32],
    g: &crate::scene::geometry::SceneGeometry,
    points: &[DVec3],
) -> Option<f64> {
    let mut normals: Vec<DVec3> = Vec::new();
    for t in triangles {
        let p = |k: usize| Vec3::from(g.vertices[tris[3 * t as usize + k] as usize].position);
        let Some(n) = crate::scene::geometry::face_normal(p(0), p(1), p(2)) else { continue };
        let n = n.as_dvec3();
        if normals.iter().all(|m| m.dot(n).abs() < 0.999) {
            normals.push(n);
            if normals.len() == 32 {
                break;
            }
        }
    }
    if normals.len() < 2 {
        return None;
    }
    let mut extents: Vec<f64> = normals
        .iter()
        .map(|n| {
            let (lo, hi) = points.iter().fold((f64::MAX, f64::MIN), |(l, h), p| (l.min(n.dot(*p)), h.max(n.dot(*p))));
            hi - lo
        })
        .collect();
    extents.sort_by(f64::total_cmp);
    Some(extents[1])
}

/// What cannot be resolved: the technique, its texel where it matters and the caster (or the
/// stated size) it is wider than.
#[derive(Debug, Clone, PartialEq)]
pub struct Unresolved {
    pub technique: ShadowTechnique,
    pub texel_m: f64,
    pub distance_m: f64,
    /// The measured part, or None where `shadows.resolve_m` stated the size.
    pub caster: Option<CasterPart>,
    pub size_m: f64,
}

impl Unresolved {
    /// The warning, naming what would resolve it.
    pub fn message(&self) -> String {
        let what = match &self.caster {
            Some(c) => {
                format!("'{}' has parts {:.3} m across {:.0} m from the camera", c.object, self.size_m, c.distance_m)
            }
            None => format!(
                "shadows.resolve_m asks for {:.3} m at the nearest shadowed receivers, {:.0} m away",
                self.size_m, self.distance_m
            ),
        };
        let instead = match self.technique {
            ShadowTechnique::Csm | ShadowTechnique::Hsm => "raise shadows.resolution, or use volumes",
            _ => "use csm, hsm or volumes",
        };
        format!(
            "warning: shadows.technique '{}' cannot resolve the shadows near the camera: its map's texel there is {:.3} m wide, and {what}; those shadows come out as texel-sized blocks or not at all ({instead})",
            self.technique.name(),
            self.texel_m,
        )
    }
}

/// The texel (metres) of the map shading a receiver `distance` metres from the camera.
fn texel_at(texels: &[MapTexel], distance: f64) -> Option<f64> {
    let last = texels.last()?;
    Some(texels.iter().find(|t| distance < t.to_m).unwrap_or(last).texel_m)
}

/// Where the scene's map technique cannot resolve what casts near the camera: the part whose
/// width is smallest against the texel at its distance (or, with `shadows.resolve_m`, the
/// texel at the nearest receivers against that size). None where every part is wider than its
/// texel, or the technique renders no map.
pub fn check(scene: &Scene) -> Option<Unresolved> {
    let texels = map_texels(scene);
    if texels.is_empty() {
        return None;
    }
    let technique = scene.file.shadows.technique;
    if let Some(size) = scene.file.shadows.resolve_m {
        let nearest = crate::renderer::shadows::maps::frame::fit_input(scene).view_depths.map_or(0.0, |d| d.0.max(0.0));
        let texel = texel_at(&texels, nearest)?;
        return (texel > size).then_some(Unresolved {
            technique,
            texel_m: texel,
            distance_m: nearest,
            caster: None,
            size_m: size,
        });
    }
    caster_parts(scene)
        .into_iter()
        .filter_map(|p| texel_at(&texels, p.distance_m).map(|t| (t / p.width_m.max(1e-9), t, p)))
        .filter(|(ratio, ..)| *ratio > 1.0)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, texel, p)| Unresolved {
            technique,
            texel_m: texel,
            distance_m: p.distance_m,
            size_m: p.width_m,
            caster: Some(p),
        })
}

/// `--explain`'s words: each map's or cascade's texel in metres and the view distances it
/// covers.
pub fn describe_texels(texels: &[MapTexel]) -> String {
    let each: Vec<String> =
        texels.iter().map(|t| format!("{} ({:.1}-{:.1} m)", metres(t.texel_m), t.from_m, t.to_m)).collect();
    format!("texels {}", each.join(", "))
}

fn metres(m: f64) -> String {
    if m < 0.1 {
        format!("{:.1} cm", m * 100.0)
    } else {
        format!("{m:.2} m")
    }
}

#[cfg(test)]
mod tests {
    use crate::renderer::shadows::maps::resolution::*;
    use crate::scene::random_scene::{random_scene_in, Family};

    #[test]
    fn a_single_map_over_5_km_cannot_resolve_a_railing_and_cascades_do_better() {
        let deck = random_scene_in(Family::Deck, 3, 160, 90).unwrap();
        let thinnest = deck.edge.as_ref().unwrap().thinnest_m as f64;
        let parts = caster_parts(&deck.scene);
        // The railing's bars are found at their own width, and the city's blocks much wider.
        let narrowest = parts.iter().map(|p| p.width_m).fold(f64::MAX, f64::min);
        assert!((narrowest - thinnest).abs() < 1e-3, "narrowest part {narrowest}, the railing's thinnest {thinnest}");
        assert!(parts.iter().filter(|p| p.object == "city").all(|p| p.width_m > 4.0));
        let mut s = deck.scene.clone();
        s.file.shadows.technique = ShadowTechnique::Lvsm;
        let single = check(&s).expect("one map over 6 km cannot resolve centimetres");
        assert!(single.texel_m > 1.0 && single.caster.is_some(), "{single:?}");
        let text = single.message();
        assert!(text.contains("lvsm") && text.contains("use csm, hsm or volumes"), "{text}");
        s.file.shadows.technique = ShadowTechnique::Csm;
        let texels = map_texels(&s);
        assert_eq!(texels.len() as u32, s.file.shadows.cascades);
        assert!(texels.windows(2).all(|w| w[0].texel_m < w[1].texel_m && w[0].to_m <= w[1].from_m + 1e-9));
        assert!(texels[0].texel_m < 0.1 * single.texel_m, "{texels:?}");
        let line = describe_texels(&texels);
        assert!(line.starts_with("texels ") && line.matches(" m)").count() == texels.len(), "{line}");
        // A stated size the first cascade resolves, and one it does not.
        s.file.shadows.resolve_m = Some(10.0 * texels[0].texel_m);
        assert!(check(&s).is_none());
        s.file.shadows.resolve_m = Some(0.5 * texels[0].texel_m);
        let stated = check(&s).expect("half a texel is not resolved");
        assert!(stated.caster.is_none() && stated.message().contains("resolve_m"), "{stated:?}");
        // No map, no check.
        s.file.shadows.technique = ShadowTechnique::Volumes;
        assert!(check(&s).is_none() && map_texels(&s).is_empty());
    }

    #[test]
    fn the_default_scene_is_resolved_by_cascades() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scenes/default.toml");
        let mut s = crate::scene::Scene::load(std::path::Path::new(path)).expect("bundled scene loads");
        for t in [ShadowTechnique::Csm, ShadowTechnique::Hsm] {
            s.file.shadows.technique = t;
            assert!(check(&s).is_none(), "{:?}", check(&s));
        }
    }
}
