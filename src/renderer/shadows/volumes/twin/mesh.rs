//! The casters' geometry as shadow volumes need it, built once when the scene loads: vertices
//! welded by position (so normal and UV seams are not taken for open edges), zero-area
//! triangles dropped, and each edge stored once as an "extended edge": its two end points and,
//! for each triangle on it, the vertex opposite the edge, so one record answers the silhouette
//! test. An edge with more than two triangles gets more records; their multiplicities add,
//! which keeps open and non-manifold meshes watertight.

use std::collections::HashMap;

use bytemuck::{Pod, Zeroable};
use glam::{DVec3, Vec3};
use rayon::prelude::*;

use crate::scene::geometry::SceneGeometry;

/// No triangle in this slot of an edge record (an open edge, or the last record of an edge
/// with an odd number of triangles).
pub const NO_TRIANGLE: u32 = u32::MAX;
/// Set on an opposite-vertex (or triangle) entry when its triangle runs the edge from b to a.
pub const REVERSED: u32 = 1 << 31;

/// One extended edge: end points `a < b` (welded vertex indices) and up to two triangles on
/// it, each as its opposite vertex (`| REVERSED` when the triangle runs b -> a).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct EdgeRecord {
    pub a: u32,
    pub b: u32,
    pub opposite: [u32; 2],
}

/// The same edge for the per-triangle method: the triangles themselves (`| REVERSED`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct TriangleEdgeRecord {
    pub a: u32,
    pub b: u32,
    pub triangle: [u32; 2],
}

/// What welding and adjacency found in one caster; printed when a scene loads.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MeshStats {
    pub input_vertices: usize,
    pub welded_vertices: usize,
    pub triangles: usize,
    /// Triangles dropped: two corners welded together, or zero area.
    pub degenerate_triangles: usize,
    pub edges: usize,
    /// Edges with one triangle.
    pub open_edges: usize,
    /// Edges with three or more triangles.
    pub non_manifold_edges: usize,
    /// Edges with two triangles running the same way (inconsistent winding).
    pub inconsistent_edges: usize,
}

impl MeshStats {
    /// A closed, consistently wound 2-manifold: the classic volume (light-facing triangles
    /// only, silhouettes once) is exact for it at half the fill of the general one.
    pub fn closed(&self) -> bool {
        self.triangles > 0 && self.open_edges == 0 && self.non_manifold_edges == 0 && self.inconsistent_edges == 0
    }
}

/// One object that casts shadows, and where its parts lie in the mesh arrays.
#[derive(Debug, Clone)]
pub struct Caster {
    /// Index in `SceneGeometry::objects`.
    pub object: u32,
    pub name: String,
    pub first_vertex: u32,
    pub first_triangle: u32,
    pub triangle_count: u32,
    pub first_edge: u32,
    pub edge_count: u32,
    pub lo: Vec3,
    pub hi: Vec3,
    pub stats: MeshStats,
}

impl Caster {
    pub fn closed(&self) -> bool {
        self.stats.closed()
    }
}

#[derive(Debug, Clone, Default)]
pub struct VolumeMesh {
    /// Welded positions of every caster; w holds the caster's index (exact in f32).
    pub positions: Vec<[f32; 4]>,
    /// Triangles in their winding order (welded indices); w holds the caster's index.
    pub triangles: Vec<[u32; 4]>,
    pub edges: Vec<EdgeRecord>,
    /// The records of `edges` for the per-triangle method, one for one.
    pub triangle_edges: Vec<TriangleEdgeRecord>,
    /// The caster of each edge record.
    pub edge_caster: Vec<u32>,
    pub casters: Vec<Caster>,
}

impl VolumeMesh {
    /// Every object that casts shadows, welded and with its extended edges.
    pub fn build(geometry: &SceneGeometry) -> Self {
        let mut mesh = VolumeMesh::default();
        let positions: Vec<Vec3> = geometry.vertices.iter().map(|v| Vec3::from(v.position)).collect();
        for (index, object) in geometry.objects.iter().enumerate() {
            if !object.casts_shadows || object.index_count == 0 {
                continue;
            }
            let range = object.first_index as usize..(object.first_index + object.index_count) as usize;
            mesh.add_caster(index as u32, &object.name, &positions, &geometry.indices[range]);
        }
        mesh
    }

    /// Adds one caster from a triangle list over `positions` (indices into it).
    pub fn add_caster(&mut self, object: u32, name: &str, positions: &[Vec3], indices: &[u32]) {
        let caster = self.casters.len() as u32;
        let first_vertex = self.positions.len() as u32;
        let first_triangle = self.triangles.len() as u32;
        let first_edge = self.edges.len() as u32;
        let mut stats = MeshStats::default();

        // Weld the vertices this caster uses, in order of first use.
        let mut used: Vec<u32> = indices.to_vec();
        used.sort_unstable();
        used.dedup();
        stats.input_vertices = used.len();
        let (lo, hi) = used.iter().fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(lo, hi), &i| {
            (lo.min(positions[i as usize]), hi.max(positions[i as usize]))
        });
        let tolerance = 1e-6 * (hi - lo).length() as f64;
        let mut welder = Welder::new(lo.as_dvec3(), tolerance);
        let mut welded_of: HashMap<u32, u32> = HashMap::with_capacity(used.len());
        for &i in &used {
            let p = positions[i as usize];
            let w = welder.weld(p.as_dvec3(), || {
                self.positions.push([p.x, p.y, p.z, caster as f32]);
                self.positions.len() as u32 - 1
            });
            welded_of.insert(i, w);
        }
        stats.welded_vertices = self.positions.len() - first_vertex as usize;

        // Triangles, without the degenerate ones.
        for t in indices.chunks_exact(3) {
            let [x, y, z] = [t[0], t[1], t[2]].map(|i| welded_of[&i]);
            let p = |i: u32| {
                Vec3::new(self.positions[i as usize][0], self.positions[i as usize][1], self.positions[i as usize][2])
                    .as_dvec3()
            };
            let zero_area = (p(y) - p(x)).cross(p(z) - p(x)) == DVec3::ZERO;
            if x == y || y == z || z == x || zero_area {
                stats.degenerate_triangles += 1;
                continue;
            }
            self.triangles.push([x, y, z, caster]);
        }
        let tris = &self.triangles[first_triangle as usize..];
        stats.triangles = tris.len();

        // Each triangle's three edges as (edge key, opposite vertex | direction, triangle).
        let mut halves: Vec<(u64, u32, u32)> = tris
            .par_iter()
            .enumerate()
            .flat_map_iter(|(k, t)| {
                let tri = first_triangle + k as u32;
                [(t[0], t[1], t[2]), (t[1], t[2], t[0]), (t[2], t[0], t[1])].map(|(from, to, opposite)| {
                    let (a, b, flag) = if from < to { (from, to, 0) } else { (to, from, REVERSED) };
                    (((a as u64) << 32) | b as u64, opposite | flag, tri | flag)
                })
            })
            .collect();
        halves.par_sort_unstable();
        let mut i = 0;
        while i < halves.len() {
            let key = halves[i].0;
            let mut j = i;
            while j < halves.len() && halves[j].0 == key {
                j += 1;
            }
            let group = &halves[i..j];
            stats.edges += 1;
            match group.len() {
                1 => stats.open_edges += 1,
                2 if (group[0].1 & REVERSED) == (group[1].1 & REVERSED) => stats.inconsistent_edges += 1,
                2 => {}
                _ => stats.non_manifold_edges += 1,
            }
            let (a, b) = ((key >> 32) as u32, key as u32);
            for pair in group.chunks(2) {
                let second = pair.get(1);
                self.edges.push(EdgeRecord { a, b, opposite: [pair[0].1, second.map_or(NO_TRIANGLE, |h| h.1)] });
                self.triangle_edges.push(TriangleEdgeRecord {
                    a,
                    b,
                    triangle: [pair[0].2, second.map_or(NO_TRIANGLE, |h| h.2)],
                });
                self.edge_caster.push(caster);
            }
            i = j;
        }
        self.casters.push(Caster {
            object,
            name: name.to_string(),
            first_vertex,
            first_triangle,
            triangle_count: stats.triangles as u32,
            first_edge,
            edge_count: self.edges.len() as u32 - first_edge,
            lo,
            hi,
            stats,
        });
    }

    pub fn position(&self, i: u32) -> Vec3 {
        let p = self.positions[i as usize];
        Vec3::new(p[0], p[1], p[2])
    }
}

/// Merges points closer than the tolerance (per axis) through a hash grid of that cell size,
/// looking in the 27 cells around a point so that neighbours across a cell border still meet.
struct Welder {
    origin: DVec3,
    cell: f64,
    grid: HashMap<[i64; 3], Vec<(DVec3, u32)>>,
}

impl Welder {
    fn new(origin: DVec3, tolerance: f64) -> Self {
        Self { origin, cell: tolerance, grid: HashMap::new() }
    }

    fn key(&self, p: DVec3) -> [i64; 3] {
        if self.cell == 0.0 {
            return [p.x.to_bits() as i64, p.y.to_bits() as i64, p.z.to_bits() as i64];
        }
        let q = (p - self.origin) / self.cell;
        [q.x.floor() as i64, q.y.floor() as i64, q.z.floor() as i64]
    }

    /// The welded index of `p`: an earlier point within the tolerance, or `make()`'s new one.
    fn weld(&mut self, p: DVec3, make: impl FnOnce() -> u32) -> u32 {
        let k = self.key(p);
        if self.cell > 0.0 {
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        if let Some(list) = self.grid.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                            if let Some(&(_, i)) = list.iter().find(|(q, _)| (*q - p).abs().max_element() <= self.cell)
                            {
                                return i;
                            }
                        }
                    }
                }
            }
        } else if let Some(&(_, i)) = self.grid.get(&k).and_then(|l| l.first()) {
            return i;
        }
        let i = make();
        self.grid.entry(k).or_default().push((p, i));
        i
    }
}

/// Logs each caster's welding and adjacency figures (open, non-manifold, degenerate).
pub fn describe(mesh: &VolumeMesh) -> Vec<String> {
    mesh.casters
        .iter()
        .map(|c| {
            let s = &c.stats;
            format!(
                "caster '{}': {} triangles, {} vertices welded to {}, {} edges ({} open, {} non-manifold, {} with inconsistent winding), {} degenerate triangles dropped; {}",
                c.name,
                s.triangles,
                s.input_vertices,
                s.welded_vertices,
                s.edges,
                s.open_edges,
                s.non_manifold_edges,
                s.inconsistent_edges,
                s.degenerate_triangles,
                if s.closed() { "closed" } else { "open: general volumes with multiplicity" }
            )
        })
        .collect()
}
