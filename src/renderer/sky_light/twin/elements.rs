//! Receiver elements of the sky light: points on every surface where the visible sky is
//! computed, interpolated between them in each pixel.
//!
//! The choice: the mesh's vertices, plus a barycentric grid over every triangle longer than
//! the patch size. Vertices alone are too coarse on large flat faces (a wall is two
//! triangles), lightmap texels would need a UV unwrap the scenes do not have, and surfels
//! would need a splatting pass to shade from. A grid needs nothing but the triangle: a pixel
//! finds its element cell from the triangle it sees and its barycentrics, so the G-buffer only
//! has to say which triangle and where. The ground is already a grid this fine near the
//! objects (`geometry::ground_grid`), so its vertices are its elements.
//!
//! Grid point (i, j) of a triangle with n steps has barycentric weights (1 - (i + j)/n, i/n, j/n)
//! for its corners 0, 1, 2. Its three corners are the mesh's vertices (shared with the
//! neighbours); the other points belong to the triangle. Every element exists once per side
//! (the second copy faces the other way), as surfaces are two-sided.
//!
//! An element's albedo is its vertex colour times its texture's mean over the element: the
//! texture sampled at the level of detail of the element's size, so that bounce light carries
//! the colour of a textured wall.

use bytemuck::{Pod, Zeroable};
use glam::{Vec2, Vec3};

use crate::renderer::sky_light::twin::contacts;
use crate::scene::material::sampling::MaterialTables;
use crate::scene::SceneGeometry;

/// Most grid steps along a triangle's side.
pub const MAX_STEPS: u32 = 32;
/// How far each element is pulled towards the inside of its triangle (see `build_at`).
const INSET: f32 = 1e-3;
/// Most elements (one side); a finer request coarsens the patch size until it fits.
pub const MAX_ELEMENTS: usize = 1 << 21;

/// Mirrors `SkyElement` in `src/renderer/sky_light/sky_elements.glsl`: position (w: the ray origin's
/// offset along the normal) and unit shading normal, front side (w: the geometric normal,
/// `pack_face`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct SkyElement {
    pub position: [f32; 4],
    pub normal: [f32; 4],
}

/// Where a triangle's own grid points start in the element list, and its steps.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq, Eq)]
pub struct TriangleGrid {
    pub offset: u32,
    pub steps: u32,
}

#[derive(Debug, Clone, Default)]
pub struct SkyElements {
    /// Front-side elements: the mesh's vertices first, then each triangle's own grid points.
    pub elements: Vec<SkyElement>,
    /// Per element: albedo (rgb) and, in w, 1 if its object receives shadows.
    pub materials: Vec<[f32; 4]>,
    pub grids: Vec<TriangleGrid>,
    /// Per triangle, three: the elements of its corners. The mesh's vertex indices, except
    /// where another surface passes through a vertex and its triangles on either side have
    /// elements of their own (`contacts`).
    pub corners: Vec<u32>,
    /// Per element: the index of its object (radiosity caster culling's receiver bounds).
    pub objects: Vec<u32>,
    /// The patch size asked for.
    pub patch_size: f32,
    /// The most grid steps a triangle got: below `MAX_STEPS` when the element budget made the
    /// largest triangles coarser than the patch size.
    pub max_steps: u32,
}

/// The geometric normal (unit) as the bits of one f32: octahedral, two snorm16 in the layout
/// of GLSL's `packSnorm2x16` (x in the low half), so `sky_elements.glsl` decodes it as
/// `face_normal` does.
pub fn pack_face(n: Vec3) -> f32 {
    let n = n.normalize_or(Vec3::Y);
    let p = Vec2::new(n.x, n.y) / (n.x.abs() + n.y.abs() + n.z.abs());
    let sign = |v: f32| if v >= 0.0 { 1.0 } else { -1.0 };
    let p = if n.z < 0.0 { Vec2::new((1.0 - p.y.abs()) * sign(p.x), (1.0 - p.x.abs()) * sign(p.y)) } else { p };
    let q = |v: f32| ((v.clamp(-1.0, 1.0) * 32767.0).round() as i16) as u16 as u32;
    f32::from_bits(q(p.x) | (q(p.y) << 16))
}

/// The geometric normal of an element's front side (`pack_face`; `element_face` in
/// `sky_elements.glsl`, line for line).
pub fn face_normal(e: &SkyElement) -> Vec3 {
    let bits = e.normal[3].to_bits();
    let half = |h: u32| (f32::from(h as u16 as i16) / 32767.0).clamp(-1.0, 1.0);
    let (x, y) = (half(bits & 0xFFFF), half(bits >> 16));
    let z = 1.0 - x.abs() - y.abs();
    let t = (-z).max(0.0);
    let x = if x >= 0.0 { x - t } else { x + t };
    let y = if y >= 0.0 { y - t } else { y + t };
    Vec3::new(x, y, z).normalize()
}

/// `face` turned to the side of the shading normal `n` (`n` itself where `face` is degenerate).
fn facing(face: Vec3, n: Vec3) -> Vec3 {
    if face.length_squared() < 1e-30 || !face.is_finite() {
        n
    } else if face.dot(n) < 0.0 {
        -face
    } else {
        face
    }
}

/// Per triangle, the grid steps the patch size asks for (1: its corners alone).
fn wanted_steps(g: &SceneGeometry, patch: f32) -> Vec<u32> {
    g.indices
        .chunks_exact(3)
        .enumerate()
        .map(|(t, tri)| {
            let own_grid = !g.objects[g.triangle_object[t] as usize].vertices_are_elements;
            let longest = longest_edge([tri[0], tri[1], tri[2]].map(|i| Vec3::from(g.vertices[i as usize].position)));
            if longest.is_finite() && own_grid {
                (longest / patch).ceil().clamp(1.0, MAX_STEPS as f32) as u32
            } else {
                1
            }
        })
        .collect()
}

fn longest_edge(p: [Vec3; 3]) -> f32 {
    (p[1] - p[0]).length().max((p[2] - p[1]).length()).max((p[0] - p[2]).length())
}

/// A triangle's own grid points (its corners are the mesh's vertices) at `n` steps.
fn own_points(n: u32) -> usize {
    ((n + 1) * (n + 2) / 2 - 3) as usize
}

/// Index among a triangle's own (non-corner) grid points of point (i, j), j the row.
pub fn local_index(i: u32, j: u32, n: u32) -> u32 {
    let linear = j * (n + 1) - j * j.saturating_sub(1) / 2 + i;
    linear - 1 - u32::from(linear > n)
}

/// The element of grid point (i, j) of a triangle (front side).
pub fn element_of(i: u32, j: u32, grid: TriangleGrid, corners: [u32; 3]) -> u32 {
    let n = grid.steps;
    if i == 0 && j == 0 {
        corners[0]
    } else if i == n && j == 0 {
        corners[1]
    } else if i == 0 && j == n {
        corners[2]
    } else {
        grid.offset + local_index(i, j, n)
    }
}

/// The three elements of the grid cell holding barycentrics (u, v) (weights of corners 1 and
/// 2) and their weights. Mirrors `sky_cell` in `src/renderer/sky_light/sky_elements.glsl`.
pub fn cell(u: f32, v: f32, grid: TriangleGrid, corners: [u32; 3]) -> ([u32; 3], [f32; 3]) {
    let n = grid.steps as f32;
    let (s, r) = (u.clamp(0.0, 1.0) * n, v.clamp(0.0, 1.0) * n);
    let i = s.floor().clamp(0.0, n - 1.0);
    let j = r.floor().clamp(0.0, n - 1.0 - i);
    let (fs, fr) = (s - i, r - j);
    let (i, j) = (i as u32, j as u32);
    let e = |a, b| element_of(a, b, grid, corners);
    if fs + fr <= 1.0 {
        ([e(i, j), e(i + 1, j), e(i, j + 1)], [1.0 - fs - fr, fs, fr])
    } else {
        ([e(i + 1, j + 1), e(i, j + 1), e(i + 1, j)], [fs + fr - 1.0, 1.0 - fs, 1.0 - fr])
    }
}

/// The ray origin's offset along the normal: 0.1 mm near the origin, growing with the
/// coordinates' rounding (2e-6 of the largest, 2 cm at 10 km, about 20 f32 steps).
pub fn origin_offset(p: Vec3) -> f32 {
    (2e-6 * p.abs().max_element()).max(1e-4)
}

impl SkyElements {
    pub fn build(geometry: &SceneGeometry, patch_size: f32) -> Self {
        let patch = patch_size.max(1e-3);
        let wanted = wanted_steps(geometry, patch);
        let elements =
            |cap: u32| geometry.vertices.len() + wanted.iter().map(|&s| own_points(s.min(cap))).sum::<usize>();
        // Over budget, the largest triangles give up steps first: a kilometre of ground needs no
        // quarter-metre elements, a small object beside it does (coarsening the patch everywhere
        // left a 2 m box with its corners alone under a 20 km ground).
        let max_steps = if elements(MAX_STEPS) <= MAX_ELEMENTS {
            MAX_STEPS
        } else {
            (1..MAX_STEPS).rev().find(|&cap| elements(cap) <= MAX_ELEMENTS).unwrap_or(1)
        };
        let steps: Vec<u32> = wanted.iter().map(|&s| s.min(max_steps)).collect();
        Self::build_at(geometry, patch, &steps, max_steps)
    }

    fn build_at(g: &SceneGeometry, patch: f32, steps: &[u32], max_steps: u32) -> Self {
        // The shading normal the rays spread about, and the geometric one below which they go
        // into the surface (`sky_light::occlusion::twin`: such a ray brings nothing).
        let element = |p: Vec3, n: Vec3, face: Vec3| {
            let n = n.normalize_or(Vec3::Y);
            SkyElement {
                position: p.extend(origin_offset(p)).to_array(),
                normal: n.extend(pack_face(facing(face, n))).to_array(),
            }
        };
        // An element on a triangle's edge may lie in the plane of the face across the edge
        // (a box's corner, a wall's foot), where a ray along that plane hits it or not by
        // rounding alone. Every element is pulled towards the inside of its triangle (a
        // vertex: of the triangles around it) by INSET of the way, so that none does.
        let mut towards = vec![(Vec3::ZERO, 0u32); g.vertices.len()];
        // A vertex's geometric normal: its triangles' normals weighted by their areas.
        let mut faces = vec![Vec3::ZERO; g.vertices.len()];
        let mut receives = vec![0.0f32; g.vertices.len()];
        let mut objects = vec![0u32; g.vertices.len()];
        let mut density = vec![0.0f32; g.vertices.len()];
        for (t, tri) in g.indices.chunks_exact(3).enumerate() {
            let c = tri.iter().map(|&i| Vec3::from(g.vertices[i as usize].position)).sum::<Vec3>() / 3.0;
            let r = g.face_normals[t][3];
            let p = [tri[0], tri[1], tri[2]].map(|i| Vec3::from(g.vertices[i as usize].position));
            let area_normal = (p[1] - p[0]).cross(p[2] - p[0]);
            for &i in tri {
                faces[i as usize] += area_normal;
                towards[i as usize].0 += c;
                towards[i as usize].1 += 1;
                receives[i as usize] = r;
                objects[i as usize] = g.triangle_object[t];
                density[i as usize] = g.uv_density_log2[t];
            }
        }
        let tables = g.materials.any_sampled().then(|| MaterialTables::new(&g.materials));
        // The texture's mean over an element `size` across: its sample at that footprint.
        let texture_mean = |material: u32, uv: Vec2, density_log2: f32, size: f32| match &tables {
            Some(t) if t.textured(material) => t.sample(material, uv, density_log2 + size.max(1e-6).log2()).truncate(),
            _ => Vec3::ONE,
        };
        let mut materials: Vec<[f32; 4]> = g
            .vertices
            .iter()
            .zip(&receives)
            .zip(&density)
            .map(|((v, &r), &d)| {
                let albedo = Vec3::from(v.albedo) * texture_mean(v.material, Vec2::from(v.uv), d, patch);
                albedo.extend(r).to_array()
            })
            .collect();
        let mut elements: Vec<SkyElement> = g
            .vertices
            .iter()
            .zip(&towards)
            .zip(&faces)
            .map(|((v, &(sum, count)), &face)| {
                let p = Vec3::from(v.position);
                let inside = if count > 0 { p + (sum / count as f32 - p) * INSET } else { p };
                element(inside, Vec3::from(v.normal), face)
            })
            .collect();
        let mut grids = Vec::with_capacity(g.indices.len() / 3);
        for (t, tri) in g.indices.chunks_exact(3).enumerate() {
            let vs = [tri[0], tri[1], tri[2]].map(|i| &g.vertices[i as usize]);
            let p = vs.map(|v| Vec3::from(v.position));
            let nrm = vs.map(|v| Vec3::from(v.normal));
            let alb = vs.map(|v| Vec3::from(v.albedo));
            let uvs = vs.map(|v| Vec2::from(v.uv));
            let receives = g.face_normals[t][3];
            let centroid = (p[0] + p[1] + p[2]) / 3.0;
            let longest = longest_edge(p);
            let steps = steps[t];
            let grid = TriangleGrid { offset: elements.len() as u32, steps };
            for j in 0..=steps {
                for i in 0..=steps - j {
                    let corner = (j == 0 && (i == 0 || i == steps)) || (i == 0 && j == steps);
                    if corner {
                        continue;
                    }
                    let (u, v) = (i as f32 / steps as f32, j as f32 / steps as f32);
                    let w = 1.0 - u - v;
                    let at = p[0] * w + p[1] * u + p[2] * v;
                    let face = (p[1] - p[0]).cross(p[2] - p[0]);
                    elements.push(element(at + (centroid - at) * INSET, nrm[0] * w + nrm[1] * u + nrm[2] * v, face));
                    let uv = uvs[0] * w + uvs[1] * u + uvs[2] * v;
                    let mean = texture_mean(vs[0].material, uv, g.uv_density_log2[t], longest / steps as f32);
                    materials.push(((alb[0] * w + alb[1] * u + alb[2] * v) * mean).extend(receives).to_array());
                    objects.push(g.triangle_object[t]);
                }
            }
            grids.push(grid);
        }
        // A vertex another surface passes through: an element per side (`contacts`).
        let mut corners = g.indices.clone();
        for (v, groups) in contacts::vertex_splits(g, patch, origin_offset) {
            let vi = v as usize;
            let p = Vec3::from(g.vertices[vi].position);
            let normal = Vec3::from(g.vertices[vi].normal);
            for (k, (triangles, centroid)) in groups.iter().enumerate() {
                let e = element(p + (*centroid - p) * contacts::SPLIT_PULL, normal, faces[vi]);
                let index = if k == 0 {
                    elements[vi] = e;
                    v
                } else {
                    elements.push(e);
                    materials.push(materials[vi]);
                    objects.push(objects[vi]);
                    (elements.len() - 1) as u32
                };
                for &t in triangles {
                    for c in &mut corners[3 * t..3 * t + 3] {
                        if *c == v {
                            *c = index;
                        }
                    }
                }
            }
        }
        SkyElements { elements, materials, grids, corners, objects, patch_size: patch, max_steps }
    }

    /// Elements of one side; element k of the back side is `count() + k`.
    pub fn count(&self) -> usize {
        self.elements.len()
    }
}

#[cfg(test)]
mod tests {
    use crate::renderer::sky_light::twin::elements::*;

    #[test]
    fn packed_face_normals_come_back_within_a_ten_thousandth() {
        let mut worst = 0.0f32;
        for i in 0..2000 {
            let (a, b) = (i as f32 * 0.618_034 % 1.0, (i as f32 + 0.5) / 2000.0);
            let (z, phi) = (1.0 - 2.0 * b, std::f32::consts::TAU * a);
            let r = (1.0 - z * z).max(0.0).sqrt();
            let n = Vec3::new(r * phi.cos(), r * phi.sin(), z);
            let e = SkyElement { position: [0.0; 4], normal: [0.0, 0.0, 0.0, pack_face(n)] };
            worst = worst.max((face_normal(&e) - n).length());
        }
        for n in [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z] {
            let e = SkyElement { position: [0.0; 4], normal: [0.0, 0.0, 0.0, pack_face(n)] };
            worst = worst.max((face_normal(&e) - n).length());
        }
        assert!(worst < 1e-4, "{worst}");
    }

    #[test]
    fn grid_indices_cover_each_triangles_own_points_once() {
        for n in 1..=9 {
            let grid = TriangleGrid { offset: 100, steps: n };
            let corners = [0, 1, 2];
            let mut seen = std::collections::BTreeSet::new();
            for j in 0..=n {
                for i in 0..=n - j {
                    seen.insert(element_of(i, j, grid, corners));
                }
            }
            let own = (n + 1) * (n + 2) / 2 - 3;
            let expected: std::collections::BTreeSet<u32> = [0, 1, 2].into_iter().chain(100..100 + own).collect();
            assert_eq!(seen, expected, "steps {n}");
        }
    }

    #[test]
    fn cells_interpolate_the_barycentrics_they_are_given() {
        let grid = TriangleGrid { offset: 3, steps: 4 };
        // Element positions in barycentric space: corners, then the own points in order.
        let mut bary = vec![(0.0f32, 0.0f32), (1.0, 0.0), (0.0, 1.0)];
        for j in 0..=4u32 {
            for i in 0..=4 - j {
                if !matches!((i, j), (0, 0) | (4, 0) | (0, 4)) {
                    bary.push((i as f32 / 4.0, j as f32 / 4.0));
                }
            }
        }
        for (u, v) in [(0.1, 0.2), (0.3, 0.68), (0.0, 0.0), (1.0, 0.0), (0.5, 0.5), (0.24, 0.26)] {
            let (e, w) = cell(u, v, grid, [0, 1, 2]);
            assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-6 && w.iter().all(|w| *w >= -1e-6));
            let back = e.iter().zip(w).fold((0.0, 0.0), |(a, b), (e, w)| {
                let (x, y) = bary[*e as usize];
                (a + x * w, b + y * w)
            });
            assert!((back.0 - u).abs() < 1e-5 && (back.1 - v).abs() < 1e-5, "({u}, {v}) -> {back:?}");
        }
    }
}
