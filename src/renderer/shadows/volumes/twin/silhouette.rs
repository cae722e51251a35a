//! Silhouette extraction, the CPU twin of `src/renderer/shadows/volumes/silhouette_*.comp`, in both forms the
//! seed research compares:
//! - per edge (extended edges): each record classifies its own triangles from their opposite
//!   vertices and sums the signed multiplicity m = Σ w·F (w: +1 if the triangle runs a -> b,
//!   F: +1 if it faces the sun, -1 if away, 0 in its plane);
//! - per triangle: classify every triangle once into a table, then each record reads the
//!   facings of its triangles and sums the same m.
//!
//! Every triangle's facing comes from one predicate evaluated on a canonical vertex order (the
//! smallest index first, the other two ascending, the sign corrected for the permutation), so
//! every record that shares a triangle gets the same answer for it, on the CPU and the GPU
//! alike. The sum is written out in a fixed order; the shaders mark it `precise`.

use glam::Vec3;

use crate::renderer::shadows::volumes::twin::mesh::{VolumeMesh, NO_TRIANGLE, REVERSED};

/// A silhouette record: which edge record, and its multiplicity (already halved for a closed
/// caster, whose edges always carry 0 or ±2: see `weight`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Silhouette {
    pub record: u32,
    pub multiplicity: i32,
}

/// +1 if triangle (x, y, z) (winding order) faces `to_sun`, -1 if it faces away, 0 if the sun
/// lies in its plane or it has no area. Mirrors `triangle_facing` in
/// `src/renderer/shadows/volumes/volumes.glsl` operation for operation.
pub fn triangle_facing(mesh: &VolumeMesh, x: u32, y: u32, z: u32, to_sun: Vec3) -> i32 {
    // Rotate so the smallest index leads (rotations keep the winding), then sort the other two.
    let (i, j, k) = if x < y && x < z {
        (x, y, z)
    } else if y < z {
        (y, z, x)
    } else {
        (z, x, y)
    };
    let (p1, p2, parity) = if j < k { (j, k, 1) } else { (k, j, -1) };
    let (p0, p1, p2) = (mesh.position(i), mesh.position(p1), mesh.position(p2));
    let (e1x, e1y, e1z) = (p1.x - p0.x, p1.y - p0.y, p1.z - p0.z);
    let (e2x, e2y, e2z) = (p2.x - p0.x, p2.y - p0.y, p2.z - p0.z);
    let cx = e1y * e2z - e1z * e2y;
    let cy = e1z * e2x - e1x * e2z;
    let cz = e1x * e2y - e1y * e2x;
    let d = cx * to_sun.x + cy * to_sun.y + cz * to_sun.z;
    let sign = if d > 0.0 {
        1
    } else if d < 0.0 {
        -1
    } else {
        0
    };
    sign * parity
}

/// A triangle's weight in the volume. An open caster's volume is the sum of every triangle's
/// prism (F as it is, 0 for edge-on). A closed caster's is the sum of the prisms of its
/// light-facing triangles only, which counts each pass of a sun ray through the object once:
/// an edge-on triangle then belongs with the ones facing away (F = -1), so that every edge
/// carries 0 or ±2 and halves exactly. (Halving a sum that held a 0 would drop the silhouettes
/// of boxes lit exactly along a face.)
pub fn weight(facing: i32, closed: bool) -> i32 {
    match (closed, facing > 0) {
        (false, _) => facing,
        (true, true) => 1,
        (true, false) => -1,
    }
}

/// The multiplicity of edge record `r` by the per-edge method, as drawn (halved for a closed
/// caster).
pub fn edge_multiplicity(mesh: &VolumeMesh, r: usize, to_sun: Vec3) -> i32 {
    let e = mesh.edges[r];
    let closed = mesh.casters[mesh.edge_caster[r] as usize].closed();
    let mut m = 0;
    for &o in &e.opposite {
        if o == NO_TRIANGLE {
            continue;
        }
        let c = o & !REVERSED;
        m += if o & REVERSED == 0 {
            weight(triangle_facing(mesh, e.a, e.b, c, to_sun), closed)
        } else {
            -weight(triangle_facing(mesh, e.b, e.a, c, to_sun), closed)
        };
    }
    if closed {
        m / 2
    } else {
        m
    }
}

/// Per-edge extraction over the records of casters for which `active(caster)` holds.
pub fn extract_per_edge(mesh: &VolumeMesh, to_sun: Vec3, active: impl Fn(u32) -> bool + Sync) -> Vec<Silhouette> {
    use rayon::prelude::*;
    (0..mesh.edges.len())
        .into_par_iter()
        .filter(|&r| active(mesh.edge_caster[r]))
        .filter_map(|r| {
            let m = edge_multiplicity(mesh, r, to_sun);
            (m != 0).then_some(Silhouette { record: r as u32, multiplicity: m })
        })
        .collect()
}

/// Per-triangle extraction: classify each active triangle once, then compare across edges.
pub fn extract_per_triangle(mesh: &VolumeMesh, to_sun: Vec3, active: impl Fn(u32) -> bool + Sync) -> Vec<Silhouette> {
    use rayon::prelude::*;
    let facing: Vec<i32> = mesh
        .triangles
        .par_iter()
        .map(|t| if active(t[3]) { triangle_facing(mesh, t[0], t[1], t[2], to_sun) } else { 0 })
        .collect();
    (0..mesh.triangle_edges.len())
        .into_par_iter()
        .filter(|&r| active(mesh.edge_caster[r]))
        .filter_map(|r| {
            let e = mesh.triangle_edges[r];
            let closed = mesh.casters[mesh.edge_caster[r] as usize].closed();
            let mut m = 0;
            for &t in &e.triangle {
                if t == NO_TRIANGLE {
                    continue;
                }
                let f = weight(facing[(t & !REVERSED) as usize], closed);
                m += if t & REVERSED == 0 { f } else { -f };
            }
            let m = if closed { m / 2 } else { m };
            (m != 0).then_some(Silhouette { record: r as u32, multiplicity: m })
        })
        .collect()
}

/// Operations each method spends, counted from the code above (and its shader twins):
/// predicates (orientation tests), floating-point operations and vertex loads per edge record,
/// for a mesh with `triangles` triangles and `records` edge records.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct OperationCount {
    pub predicates_per_edge: f64,
    pub flops_per_edge: f64,
    pub loads_per_edge: f64,
}

/// One orientation predicate: 6 subtractions, a cross product (6 multiplications, 3
/// subtractions) and a dot product (3 multiplications, 2 additions).
const PREDICATE_FLOPS: f64 = 20.0;

pub fn operations_per_edge(triangles: usize, records: usize, per_triangle: bool) -> OperationCount {
    let per_record = |x: f64| x * triangles as f64 / records.max(1) as f64;
    if per_triangle {
        // Each triangle classified once (3 vertex loads), each record loads two facings and adds.
        OperationCount {
            predicates_per_edge: per_record(1.0),
            flops_per_edge: per_record(PREDICATE_FLOPS) + 2.0,
            loads_per_edge: per_record(3.0) + 2.0,
        }
    } else {
        // Each record tests its (up to) two triangles: two predicates, its two end points and
        // two opposite vertices loaded.
        OperationCount { predicates_per_edge: 2.0, flops_per_edge: 2.0 * PREDICATE_FLOPS + 2.0, loads_per_edge: 4.0 }
    }
}
