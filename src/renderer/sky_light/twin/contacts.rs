//! Elements split where another surface passes through them.
//!
//! A wall standing on a graded ground passes through the ground's vertices on its foot line.
//! One element there, shared by the floor inside and the ground outside, sends its rays from
//! the wall's own plane. They see the open sky outside as much as the box inside, and every
//! floor pixel within a patch of the wall interpolated that brighter value: +4.5% on the
//! floor of an open cube under the sky, +0.8% with the split (`tests/sky_light/enclosures.rs`).
//!
//! So a vertex that a surface not its own passes through gets one element per side. Its
//! triangles are grouped by the side of each such surface's plane their centroid lies on.
//! Each group's element is pulled into the group's triangles, far enough that its rays leave
//! from that side, and the triangles' corners name their group's element. A pixel
//! interpolates the elements of its own side, as a path would see from there.

use std::collections::HashMap;

use glam::{IVec3, Vec3};
use rayon::prelude::*;

use crate::scene::SceneGeometry;

/// How far (of the way to its group's centroid) a split element is pulled: a millimetre in a
/// 0.25 m patch, well past the rays' offset from the plane it was on.
pub const SPLIT_PULL: f32 = 0.01;
/// The most planes through one vertex that split it (a box's corner on the ground has two).
const MOST_PLANES: usize = 4;
/// Levels of the triangle hash: cells up to a sixteenth of a patch times 2^30 (16 000 km at
/// 0.25 m).
const MOST_LEVELS: u32 = 30;

/// Per vertex that other surfaces pass through: its triangles grouped by side, each group
/// (its triangles, the centroid they pull towards). The first group keeps the vertex's own
/// element; each other group gets a new one. A surface passes through a vertex where it comes
/// within `tolerance(position)` of it (the rays' own offset from their surface).
pub fn vertex_splits(
    g: &SceneGeometry,
    patch: f32,
    tolerance: impl Fn(Vec3) -> f32 + Sync,
) -> Vec<(u32, Vec<(Vec<usize>, Vec3)>)> {
    let p = |i: u32| Vec3::from(g.vertices[i as usize].position);
    let tris: Vec<[u32; 3]> = g.indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
    // Triangles hashed in a grid of levels: each in the level whose cells are at least its
    // size (so in at most 2 x 2 x 2 cells), a vertex looking in its cell at every level. Cells
    // of level k are a sixteenth of a patch times 2^k, so that a vertex meets only triangles
    // about its own size or larger (a dense mesh's cell of small triangles is small).
    let base = patch.max(1e-3) / 16.0;
    let key = |v: Vec3, level: u32| (level, (v / (base * (1u64 << level) as f32)).floor().as_ivec3());
    let mut hash: HashMap<(u32, IVec3), Vec<usize>> = HashMap::new();
    let mut levels = 0;
    for (t, tri) in tris.iter().enumerate() {
        let (lo, hi) = tri.iter().fold((Vec3::MAX, Vec3::MIN), |(l, h), &i| (l.min(p(i)), h.max(p(i))));
        // Grown by the tolerance, so that a vertex just across a cell's edge still finds it.
        let grow = Vec3::splat(tolerance(lo.abs().max(hi.abs())));
        let (lo, hi) = (lo - grow, hi + grow);
        let size = (hi - lo).max_element();
        if !size.is_finite() {
            continue;
        }
        let level = (size / base).max(1.0).log2().ceil().min(MOST_LEVELS as f32) as u32;
        levels = levels.max(level + 1);
        let (a, b) = (key(lo, level).1, key(hi, level).1);
        for x in a.x..=b.x {
            for y in a.y..=b.y {
                for z in a.z..=b.z {
                    hash.entry((level, IVec3::new(x, y, z))).or_default().push(t);
                }
            }
        }
    }
    // Each triangle's plane (unit normal, offset), for a cheap first test.
    let triangle_planes: Vec<Option<(Vec3, f32)>> = tris
        .iter()
        .map(|t| {
            let n = (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0])).try_normalize()?;
            Some((n, n.dot(p(t[0]))))
        })
        .collect();
    let mut around: Vec<Vec<usize>> = vec![Vec::new(); g.vertices.len()];
    for (t, tri) in tris.iter().enumerate() {
        for &i in tri {
            around[i as usize].push(t);
        }
    }
    let centroid = |t: usize| tris[t].iter().map(|&i| p(i)).sum::<Vec3>() / 3.0;
    let split = |v: usize| -> Option<(u32, Vec<(Vec<usize>, Vec3)>)> {
        let own = &around[v];
        if own.len() < 2 {
            return None;
        }
        let at = p(v as u32);
        let tolerance = tolerance(at);
        let near = (0..levels).filter_map(|level| hash.get(&key(at, level))).flatten();
        let planes: Vec<Vec3> = near
            .filter(|&&t| triangle_planes[t].is_some_and(|(n, d)| (n.dot(at) - d).abs() <= tolerance))
            .filter(|&&t| !tris[t].contains(&(v as u32)))
            .filter_map(|&t| passes_through(tris[t].map(p), at, tolerance))
            .fold(Vec::new(), |mut planes, n| {
                if planes.len() < MOST_PLANES && planes.iter().all(|m: &Vec3| m.dot(n).abs() < 0.999) {
                    planes.push(n);
                }
                planes
            });
        if planes.is_empty() {
            return None;
        }
        // Group the vertex's triangles by the side of each plane their centroid lies on.
        let mut groups: Vec<(u32, Vec<usize>)> = Vec::new();
        for &t in own {
            let d = centroid(t) - at;
            let signature = planes.iter().enumerate().fold(0u32, |s, (k, n)| s | (u32::from(n.dot(d) < 0.0) << k));
            match groups.iter_mut().find(|g| g.0 == signature) {
                Some(g) => g.1.push(t),
                None => groups.push((signature, vec![t])),
            }
        }
        if groups.len() < 2 {
            return None;
        }
        let groups = groups
            .into_iter()
            .map(|(_, ts)| {
                let c = ts.iter().map(|&t| centroid(t)).sum::<Vec3>() / ts.len() as f32;
                (ts, c)
            })
            .collect();
        Some((v as u32, groups))
    };
    (0..g.vertices.len()).into_par_iter().filter_map(split).collect()
}

/// The unit normal of triangle `t`'s plane where it passes within `tolerance` of `at` (inside
/// its edges, or within the tolerance of them); None elsewhere.
fn passes_through(t: [Vec3; 3], at: Vec3, tolerance: f32) -> Option<Vec3> {
    let n = (t[1] - t[0]).cross(t[2] - t[0]).try_normalize()?;
    if n.dot(at - t[0]).abs() > tolerance {
        return None;
    }
    // Inside each edge, allowing the tolerance.
    for k in 0..3 {
        let (a, b) = (t[k], t[(k + 1) % 3]);
        let inward = n.cross(b - a).normalize_or_zero();
        if inward.dot(at - a) < -tolerance {
            return None;
        }
    }
    Some(n)
}

#[cfg(test)]
mod tests {
    use crate::renderer::sky_light::twin::contacts::*;
    use crate::scene::geometry::{ground_grid, MeshData, SceneGeometry};
    use glam::Mat4;

    #[test]
    fn a_wall_on_a_graded_ground_splits_the_vertices_on_its_foot_and_no_others() {
        let mut g = SceneGeometry::default();
        let focus = Some((Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 2.0, 1.0)));
        g.push_object("ground", &ground_grid(12.0, Vec3::splat(0.5), focus, 0.25), Mat4::IDENTITY, false, true);
        // A wall in the plane x = -1 from z = -1 to 1, 2 m high, standing on the ground.
        let wall = MeshData {
            positions: vec![
                Vec3::new(-1.0, 0.0, -1.0),
                Vec3::new(-1.0, 0.0, 1.0),
                Vec3::new(-1.0, 2.0, 1.0),
                Vec3::new(-1.0, 2.0, -1.0),
            ],
            normals: vec![Vec3::X; 4],
            albedo: vec![Vec3::ONE; 4],
            indices: vec![0, 1, 2, 0, 2, 3],
            ..MeshData::default()
        };
        g.push_object("wall", &wall, Mat4::IDENTITY, true, true);
        let splits = vertex_splits(&g, 0.25, |_| 1e-4);
        assert!(!splits.is_empty());
        for (v, groups) in &splits {
            let at = Vec3::from(g.vertices[*v as usize].position);
            // Ground vertices on the wall's foot, between its ends (the ends only touch it).
            assert!((at.x + 1.0).abs() < 1e-4 && at.y.abs() < 1e-4 && at.z.abs() <= 1.0 + 1e-4, "{at}");
            assert_eq!(groups.len(), 2, "{at}");
            let sides: Vec<f32> = groups.iter().map(|(_, c)| (c.x + 1.0).signum()).collect();
            assert!(sides.contains(&1.0) && sides.contains(&-1.0), "{at}: {sides:?}");
        }
        // Every ground vertex strictly between the wall's ends on its line (0.25 m apart).
        assert!(splits.len() >= 7, "{} split", splits.len());
    }
}
