//! Fill: how many pixels the stencil pass rasterises for a volume, counted with overdraw, from
//! the CPU twin's geometry clipped to the view in homogeneous coordinates. It is what clamping
//! the volumes to the receivers saves, measured the same way on every device.

use glam::{DMat4, DVec4, Vec3};

use crate::camera::Camera;
use crate::renderer::shadows::volumes::twin::casters::CasterState;
use crate::renderer::shadows::volumes::twin::extrude::VolumeGeometry;
use crate::renderer::shadows::volumes::twin::mesh::VolumeMesh;

/// Clips a polygon in clip space to 0 <= z <= w and |x|, |y| <= w (Sutherland-Hodgman; points at
/// infinity, w = 0, clip like any other).
fn clip(mut poly: Vec<DVec4>) -> Vec<DVec4> {
    let planes: [fn(DVec4) -> f64; 6] =
        [|p| p.w + p.x, |p| p.w - p.x, |p| p.w + p.y, |p| p.w - p.y, |p| p.z, |p| p.w - p.z];
    for plane in planes {
        if poly.is_empty() {
            break;
        }
        let mut out = Vec::with_capacity(poly.len() + 2);
        for i in 0..poly.len() {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            let (da, db) = (plane(a), plane(b));
            if da >= 0.0 {
                out.push(a);
            }
            if (da >= 0.0) != (db >= 0.0) {
                out.push(a + (b - a) * (da / (da - db)));
            }
        }
        poly = out;
    }
    poly
}

/// Screen area in pixels of a triangle given in clip space.
fn pixels(tri: [DVec4; 3], width: f64, height: f64) -> f64 {
    let poly = clip(tri.to_vec());
    if poly.len() < 3 {
        return 0.0;
    }
    let screen: Vec<(f64, f64)> = poly
        .iter()
        .filter(|p| p.w > 0.0)
        .map(|p| ((p.x / p.w + 1.0) * 0.5 * width, (p.y / p.w + 1.0) * 0.5 * height))
        .collect();
    let mut twice = 0.0;
    for i in 0..screen.len() {
        let (a, b) = (screen[i], screen[(i + 1) % screen.len()]);
        twice += a.0 * b.1 - b.0 * a.1;
    }
    0.5 * twice.abs()
}

/// Pixels the volume geometry covers, with overdraw: side quads, near caps and dark caps.
pub fn covered_pixels(
    g: &VolumeGeometry,
    mesh: &VolumeMesh,
    states: &[CasterState],
    to_sun: Vec3,
    camera: &Camera,
) -> f64 {
    let vp: DMat4 = camera.projection() * camera.view();
    let (w, h) = (camera.width as f64, camera.height as f64);
    let mut total = 0.0;
    for q in g.depth_pass_quads.iter().chain(&g.depth_fail_quads) {
        for t in q.chunks_exact(3) {
            total += pixels([t[0], t[1], t[2]].map(|v| vp * v.as_dvec4()), w, h);
        }
    }
    let at = |i: u32, dark: bool| {
        let p = mesh.positions[i as usize];
        let mut v = Vec3::new(p[0], p[1], p[2]);
        if dark {
            v -= to_sun * states[p[3] as usize].clamp;
        }
        vp * v.as_dvec3().extend(1.0)
    };
    for c in &g.near_caps {
        total += pixels([at(c[0], false), at(c[1], false), at(c[2], false)], w, h);
    }
    for c in &g.dark_caps {
        total += pixels([at(c[0], true), at(c[1], true), at(c[2], true)], w, h);
    }
    total
}

#[cfg(test)]
mod tests {
    use crate::renderer::shadows::volumes::twin::fill::*;

    #[test]
    fn a_triangle_covering_the_view_clips_to_the_screen() {
        // Far outside the screen in x and y, inside in depth: clipped to the full 100 x 50.
        let t =
            [DVec4::new(-10.0, -10.0, 0.5, 1.0), DVec4::new(30.0, -10.0, 0.5, 1.0), DVec4::new(-10.0, 30.0, 0.5, 1.0)];
        assert!((pixels(t, 100.0, 50.0) - 5000.0).abs() < 1e-6);
        // Wholly in front of the near plane (z > w): nothing.
        let near = t.map(|p| DVec4::new(p.x, p.y, 2.0, 1.0));
        assert_eq!(pixels(near, 100.0, 50.0), 0.0);
    }
}
