//! Stencil shadow volumes as plain geometry, without Vulkan: the casters' welded mesh with its
//! extended edges (`mesh`), silhouette extraction by edge and by triangle (`silhouette`), which
//! casters need a volume this frame and how each is counted (`casters`), and the volume's
//! quads and caps (`extrude`). The GPU passes in `renderer::shadows::volumes` do the same in
//! compute; these are their CPU twins, held to agree by tests.

pub mod casters;
pub mod extrude;
pub mod fill;
pub mod mesh;
pub mod silhouette;

use glam::Vec3;

use crate::scene::description::VolumeCounting;
use crate::scene::{Scene, SilhouetteMethod};

pub use casters::{classify, CasterMode, CasterState, FrameVolumes};
pub use mesh::VolumeMesh;

/// The bounds of every object that receives shadows and may be in view.
pub fn receivers_in_view(scene: &Scene) -> (Vec3, Vec3) {
    let g = &scene.geometry;
    let frustum = scene.camera.frustum();
    let mut lo = Vec3::splat(f32::MAX);
    let mut hi = Vec3::splat(f32::MIN);
    for o in g.objects.iter().filter(|o| o.receives_shadows && o.index_count > 0) {
        let (a, b) = g.object_bounds(o);
        if frustum.intersects_box(a.as_dvec3(), b.as_dvec3()) {
            lo = lo.min(a);
            hi = hi.max(b);
        }
    }
    (lo, hi)
}

/// What the frame's culling needs: camera, sun, receivers, the scene's volume settings.
pub fn frame_volumes(scene: &Scene) -> FrameVolumes {
    let s = &scene.file.shadows;
    let mut f =
        FrameVolumes::new(&scene.camera, scene.lighting.sun_direction.0, receivers_in_view(scene), s.volume_clamp);
    f.force = match s.volume_counting {
        VolumeCounting::Auto => None,
        VolumeCounting::DepthPass => Some(CasterMode::DepthPass),
        VolumeCounting::DepthFail => Some(CasterMode::DepthFail),
    };
    f
}

/// One frame of shadow volumes on the CPU: every caster's state, the silhouettes (sorted by
/// record) and the volume geometry. The twin of the GPU passes up to the stencil.
pub struct CpuVolumes {
    pub states: Vec<CasterState>,
    pub silhouettes: Vec<silhouette::Silhouette>,
    pub geometry: extrude::VolumeGeometry,
}

pub fn cpu_frame(scene: &Scene, mesh: &VolumeMesh) -> CpuVolumes {
    let f = frame_volumes(scene);
    let states: Vec<CasterState> = mesh.casters.iter().map(|c| classify(c.lo, c.hi, &f)).collect();
    let active = |c: u32| states[c as usize].mode != CasterMode::Culled;
    let mut silhouettes = match scene.file.shadows.silhouette {
        SilhouetteMethod::PerEdge => silhouette::extract_per_edge(mesh, f.to_sun, active),
        SilhouetteMethod::PerTriangle => silhouette::extract_per_triangle(mesh, f.to_sun, active),
    };
    silhouettes.sort();
    let geometry = extrude::extrude(mesh, &silhouettes, &states, f.to_sun);
    CpuVolumes { states, silhouettes, geometry }
}

/// What the GPU counted in a frame (read back with the frame; `renderer::shadows::volumes` reads it from the counters).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct VolumeStats {
    pub edges_tested: u32,
    pub silhouettes: u32,
    pub depth_pass_quads: u32,
    pub depth_fail_quads: u32,
    pub near_cap_triangles: u32,
    pub dark_cap_triangles: u32,
    pub casters_culled: u32,
    pub casters_depth_pass: u32,
    pub casters_depth_fail: u32,
    pub overflowed: bool,
}

/// The scene's casters as shadow volumes need them (welded, with extended edges), built once
/// per geometry.
pub fn volume_mesh(scene: &Scene) -> std::sync::Arc<VolumeMesh> {
    scene.derived(0, |s| VolumeMesh::build(&s.geometry))
}

#[cfg(test)]
mod tests {
    //! The volume geometry counts right: for a point and an eye, the signed crossings of the
    //! generated quads and caps (depth-fail: behind the point; depth-pass: between the eye and
    //! the point) equal the number of casters' triangles between the point and the sun (each
    //! closed caster's volume counted once, so its crossings halved).
    use glam::{DVec3, Vec3};

    use crate::renderer::shadows::volumes::twin::casters::{CasterMode, CasterState, Reason};
    use crate::renderer::shadows::volumes::twin::extrude::{extrude, VolumeGeometry};
    use crate::renderer::shadows::volumes::twin::mesh::VolumeMesh;
    use crate::renderer::shadows::volumes::twin::silhouette::{extract_per_edge, extract_per_triangle};

    fn cube(min: Vec3, size: f32) -> (Vec<Vec3>, Vec<u32>) {
        let p: Vec<Vec3> = (0..8)
            .map(|i| min + size * Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32))
            .collect();
        #[rustfmt::skip]
        let idx = vec![
            0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, // -z, +z
            0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, // -y, +y
            0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5, // -x, +x
        ];
        (p, idx)
    }

    /// Möller-Trumbore in f64, both sides, returning t > 1e-9.
    fn hit(o: DVec3, d: DVec3, a: DVec3, b: DVec3, c: DVec3) -> Option<f64> {
        let (e1, e2) = (b - a, c - a);
        let p = d.cross(e2);
        let det = e1.dot(p);
        if det.abs() < 1e-14 {
            return None;
        }
        let s = o - a;
        let u = s.dot(p) / det;
        let q = s.cross(e1);
        let v = d.dot(q) / det;
        let t = e2.dot(q) / det;
        (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 1e-9).then_some(t)
    }

    /// Signed crossings of the volume triangles along o + t d for t in (t_lo, t_hi); a face whose
    /// normal points along d (leaving a volume) counts +1, against d -1.
    fn crossings(g: &VolumeGeometry, mesh: &VolumeMesh, l: DVec3, o: DVec3, d: DVec3, t_lo: f64, t_hi: f64) -> i32 {
        let mut tris: Vec<[DVec3; 3]> = Vec::new();
        for q in g.depth_pass_quads.iter().chain(&g.depth_fail_quads) {
            for t in q.chunks(3) {
                tris.push([t[0], t[1], t[2]].map(|v| (v.truncate() / v.w).as_dvec3()));
            }
        }
        let at = |i: u32| mesh.position(i).as_dvec3();
        for c in g.near_caps.iter().chain(&g.dark_caps) {
            tris.push([at(c[0]), at(c[1]), at(c[2])]);
        }
        // Dark caps sit at the clamp: the test uses one clamp for every caster.
        let mut n = 0;
        for (k, t) in tris.iter().enumerate() {
            let mut t = *t;
            if k >= tris.len() - g.dark_caps.len() {
                t = t.map(|v| v - l * 50.0);
            }
            if let Some(s) = hit(o, d, t[0], t[1], t[2]) {
                if s > t_lo && s < t_hi {
                    let normal = (t[1] - t[0]).cross(t[2] - t[0]);
                    n += if normal.dot(d) > 0.0 { 1 } else { -1 };
                }
            }
        }
        n
    }

    #[test]
    fn crossings_of_the_volume_count_the_triangles_between_point_and_sun() {
        // An oblique sun, and one exactly in the plane of the cube's +-z faces (edge-on faces
        // must not drop the silhouettes around them).
        let checked = crossings_count_the_triangles_for(Vec3::new(0.1, 1.0, 0.05).normalize());
        assert!(checked.iter().all(|&c| c > 0), "lit, single and double shadow all occur: {checked:?}");
        let checked = crossings_count_the_triangles_for(Vec3::new(1.0, 1.0, 0.0).normalize());
        assert!(checked[0] > 0 && checked[1] > 0, "lit and shadowed points occur: {checked:?}");
    }

    fn crossings_count_the_triangles_for(to_sun: Vec3) -> [usize; 3] {
        let mut mesh = VolumeMesh::default();
        let (p, i) = cube(Vec3::new(0.0, 2.0, 0.0), 1.0);
        mesh.add_caster(0, "closed cube", &p, &i);
        // An open sheet (one triangle pair) higher up, overlapping the cube's shadow.
        let sheet = vec![
            Vec3::new(-0.5, 5.0, -0.5),
            Vec3::new(1.5, 5.0, -0.5),
            Vec3::new(1.5, 5.0, 1.5),
            Vec3::new(-0.5, 5.0, 1.5),
        ];
        mesh.add_caster(1, "open sheet", &sheet, &[0, 1, 2, 0, 2, 3]);
        assert!(mesh.casters[0].closed() && !mesh.casters[1].closed());
        let states = vec![
            CasterState {
                mode: CasterMode::DepthFail,
                reason: Reason::NearPlaneInside,
                clamp: 50.0,
                dark_caps: true
            };
            2
        ];
        let sil = extract_per_edge(&mesh, to_sun, |_| true);
        assert_eq!(sil, {
            let mut s = extract_per_triangle(&mesh, to_sun, |_| true);
            s.sort();
            s
        });
        let g = extrude(&mesh, &sil, &states, to_sun);
        let pass_states = vec![
            CasterState {
                mode: CasterMode::DepthPass,
                reason: Reason::NearPlaneOutside,
                clamp: 50.0,
                dark_caps: true
            };
            2
        ];
        let g_pass = extrude(&mesh, &sil, &pass_states, to_sun);
        assert!(g_pass.near_caps.is_empty() && !g_pass.depth_pass_quads.is_empty());
        let eye = DVec3::new(-6.0, 3.0, 7.0);
        let mut checked = [0; 3];
        for x in 0..20 {
            for z in 0..20 {
                let p = DVec3::new(-3.013 + x as f64 * 0.2731, 0.0, -1.007 + z as f64 * 0.1627);
                let l = to_sun.as_dvec3();
                // The truth: closed cube crossings / 2 + sheet crossings.
                let cube_hits = i
                    .chunks(3)
                    .filter(|t| {
                        hit(p, l, p_at(&p_of(&mesh, 0), t[0]), p_at(&p_of(&mesh, 0), t[1]), p_at(&p_of(&mesh, 0), t[2]))
                            .is_some()
                    })
                    .count();
                let sheet_hits = [[0, 1, 2], [0, 2, 3]]
                    .iter()
                    .filter(|t| {
                        hit(p, l, sheet[t[0]].as_dvec3(), sheet[t[1]].as_dvec3(), sheet[t[2]].as_dvec3()).is_some()
                    })
                    .count();
                let truth = (cube_hits / 2 + sheet_hits) as i32;
                let d = (p - eye).normalize();
                let dist = (p - eye).length();
                // Depth-fail: faces behind the point.
                let zfail = crossings(&g, &mesh, l, eye, d, dist + 1e-9, f64::INFINITY);
                assert_eq!(zfail, truth, "depth-fail count at {p}");
                // Depth-pass: faces between the eye (outside every volume) and the point,
                // entering counts +1, so the sign is the opposite of `crossings`.
                let zpass = -crossings(&g_pass, &mesh, l, eye, d, 1e-9, dist - 1e-9);
                assert_eq!(zpass, truth, "depth-pass count at {p}");
                checked[truth.min(2) as usize] += 1;
            }
        }
        return checked;

        fn p_of(mesh: &VolumeMesh, _c: usize) -> Vec<Vec3> {
            (0..8).map(|k| mesh.position(k)).collect()
        }
        fn p_at(p: &[Vec3], i: u32) -> DVec3 {
            p[i as usize].as_dvec3()
        }
    }
}
