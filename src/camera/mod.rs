//! A pinhole camera shared by both backends: the GPU draws with `view_projection`, the CPU twin
//! casts `primary_ray` through the same pixel centres, so their images line up pixel for pixel.

use glam::{DMat4, DVec3, Mat4, Vec3};

#[derive(Debug, Clone, Copy)]
pub struct Camera {
    pub position: DVec3,
    /// Unit vectors of the camera frame in scene space; the camera looks along `forward`.
    pub forward: DVec3,
    pub right: DVec3,
    pub up: DVec3,
    /// Pinhole intrinsics in pixels: focal lengths and principal point (y measured downwards).
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub near: f64,
    pub width: u32,
    pub height: u32,
}

impl Camera {
    #[rustfmt::skip]
    pub fn view(&self) -> DMat4 {
        // Rows are the camera axes (right, up, back); the camera looks down -Z of view space.
        let (r, u, b) = (self.right, self.up, -self.forward);
        let p = self.position;
        DMat4::from_cols_array(&[
            r.x, u.x, b.x, 0.0,
            r.y, u.y, b.y, 0.0,
            r.z, u.z, b.z, 0.0,
            -r.dot(p), -u.dot(p), -b.dot(p), 1.0,
        ])
    }

    /// Vulkan clip space (y down) with reversed Z and an infinite far plane: depth = near / view
    /// distance, so precision is spread evenly in log depth and no far plane clips the ground.
    #[rustfmt::skip]
    pub fn projection(&self) -> DMat4 {
        let (w, h) = (self.width as f64, self.height as f64);
        DMat4::from_cols_array(&[
            2.0 * self.fx / w, 0.0, 0.0, 0.0,
            0.0, -2.0 * self.fy / h, 0.0, 0.0,
            1.0 - 2.0 * self.cx / w, 1.0 - 2.0 * self.cy / h, 0.0, -1.0,
            0.0, 0.0, self.near, 0.0,
        ])
    }

    pub fn view_projection(&self) -> Mat4 {
        (self.projection() * self.view()).as_mat4()
    }

    /// Unit direction through the centre of pixel (px, py), row 0 at the top.
    pub fn primary_ray(&self, px: u32, py: u32) -> Vec3 {
        let u = px as f64 + 0.5;
        let v = py as f64 + 0.5;
        let x = (u - self.cx) / self.fx;
        let y = -(v - self.cy) / self.fy;
        (self.forward + x * self.right + y * self.up).normalize().as_vec3()
    }

    /// The view volume: the near plane and the four sides through the image's edges (no far
    /// plane: the projection's far plane is at infinity).
    /// The near plane's four corners (the view volume's vertices; it has no far plane).
    pub fn near_corners(&self) -> [DVec3; 4] {
        let (w, h) = (self.width as f64, self.height as f64);
        let ray =
            |u: f64, v: f64| self.forward + (u - self.cx) / self.fx * self.right - (v - self.cy) / self.fy * self.up;
        // Each ray has unit length along the optical axis.
        [ray(0.0, 0.0), ray(w, 0.0), ray(0.0, h), ray(w, h)].map(|r| self.position + r * self.near)
    }

    pub fn frustum(&self) -> Frustum {
        let (w, h) = (self.width as f64, self.height as f64);
        // Rays through the image corners, as `primary_ray` makes them (unnormalised).
        let ray =
            |u: f64, v: f64| self.forward + (u - self.cx) / self.fx * self.right - (v - self.cy) / self.fy * self.up;
        let (tl, tr, bl, br) = (ray(0.0, 0.0), ray(w, 0.0), ray(0.0, h), ray(w, h));
        let centre = ray(0.5 * w, 0.5 * h);
        let inward = |a: DVec3, b: DVec3| {
            let n = a.cross(b).normalize();
            // Orient towards the ray through the image centre (always inside the frustum, even
            // with the principal point off the image).
            if n.dot(centre) < 0.0 {
                -n
            } else {
                n
            }
        };
        let p = self.position;
        let side = |n: DVec3| (n, -n.dot(p));
        Frustum {
            planes: [
                (self.forward, -self.forward.dot(p + self.forward * self.near)),
                side(inward(tl, bl)),
                side(inward(br, tr)),
                side(inward(tr, tl)),
                side(inward(bl, br)),
            ],
        }
    }

    /// Distance along the optical axis: the `depth` AOV.
    /// One pixel's angular size at the image centre, radians (its height over the focal
    /// length): how wide a pixel's cone opens, for the textures' level of detail.
    pub fn pixel_angle(&self) -> f32 {
        (1.0 / self.fy.max(1e-9)) as f32
    }

    pub fn view_depth(&self, point: Vec3) -> f32 {
        (point.as_dvec3() - self.position).dot(self.forward) as f32
    }
}

/// Half-spaces `n · x + d >= 0` whose intersection is the view volume.
#[derive(Debug, Clone, Copy)]
pub struct Frustum {
    pub planes: [(DVec3, f64); 5],
}

impl Frustum {
    /// Conservative: false only if the box lies wholly outside one plane.
    pub fn intersects_box(&self, lo: DVec3, hi: DVec3) -> bool {
        self.planes.iter().all(|&(n, d)| {
            // The box corner furthest along the plane's normal.
            let corner = DVec3::new(
                if n.x >= 0.0 { hi.x } else { lo.x },
                if n.y >= 0.0 { hi.y } else { lo.y },
                if n.z >= 0.0 { hi.z } else { lo.z },
            );
            n.dot(corner) + d >= 0.0
        })
    }

    pub fn contains(&self, p: DVec3) -> bool {
        self.planes.iter().all(|&(n, d)| n.dot(p) + d >= 0.0)
    }

    /// The range of `depth(x)` (a linear function, such as view depth) over the part of a box
    /// inside the view volume, or None when none is. Exact: a linear function's extremes over
    /// the convex intersection lie at its vertices, which are the box's faces clipped by the
    /// planes, plus the near plane's corners that lie inside the box (`near_corners`).
    pub fn range_over_box(
        &self,
        lo: DVec3,
        hi: DVec3,
        near_corners: &[DVec3; 4],
        depth: impl Fn(DVec3) -> f64,
    ) -> Option<(f64, f64)> {
        let c = |i: usize| {
            DVec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            )
        };
        const FACES: [[usize; 4]; 6] =
            [[0, 2, 6, 4], [1, 3, 7, 5], [0, 1, 5, 4], [2, 3, 7, 6], [0, 1, 3, 2], [4, 5, 7, 6]];
        let mut range: Option<(f64, f64)> = None;
        let mut take = |p: DVec3| {
            let d = depth(p);
            range = Some(range.map_or((d, d), |(a, b)| (a.min(d), b.max(d))));
        };
        for face in FACES {
            let mut poly: Vec<DVec3> = face.iter().map(|&i| c(i)).collect();
            for &(n, d) in &self.planes {
                poly = clip_polygon(&poly, n, d);
                if poly.is_empty() {
                    break;
                }
            }
            poly.into_iter().for_each(&mut take);
        }
        let inside_box = |p: &DVec3| p.cmpge(lo).all() && p.cmple(hi).all();
        near_corners.iter().filter(|p| inside_box(p)).for_each(|&p| take(p));
        range
    }
}

/// Sutherland-Hodgman: the part of a convex polygon where `n . x + d >= 0`.
fn clip_polygon(poly: &[DVec3], n: DVec3, d: f64) -> Vec<DVec3> {
    let mut out = Vec::with_capacity(poly.len() + 1);
    for (k, &a) in poly.iter().enumerate() {
        let b = poly[(k + 1) % poly.len()];
        let (da, db) = (n.dot(a) + d, n.dot(b) + d);
        if da >= 0.0 {
            out.push(a);
        }
        if (da >= 0.0) != (db >= 0.0) {
            out.push(a + (b - a) * (da / (da - db)));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use crate::camera::*;
    use crate::scene::description::CameraDesc;

    fn camera() -> Camera {
        let desc = CameraDesc {
            position: [1.0, 2.0, 3.0],
            target: [4.0, 1.0, -2.0],
            vfov_deg: 60.0,
            intrinsics: None,
            near_m: Some(0.1),
            gltf_camera: None,
        };
        Camera::from_desc(&desc, 64, 48).unwrap()
    }

    #[test]
    fn the_depth_range_of_a_box_covers_only_what_the_view_sees() {
        // Eye 1.7 m above a 12 km ground box, looking down the -z axis and slightly down.
        let desc = CameraDesc {
            position: [0.0, 1.7, 0.0],
            target: [0.0, 0.0, -6.0],
            vfov_deg: 60.0,
            intrinsics: None,
            near_m: Some(0.1),
            gltf_camera: None,
        };
        let cam = Camera::from_desc(&desc, 160, 120).unwrap();
        let f = cam.frustum();
        let near = cam.near_corners();
        let depth = |p: DVec3| (p - cam.position).dot(cam.forward);
        let (a, b) = f.range_over_box(DVec3::new(-6e3, -0.01, -6e3), DVec3::new(6e3, 0.0, 6e3), &near, depth).unwrap();
        // The lowest view ray meets the ground ahead, not under the eye; the horizon is far.
        let pitch = (1.7f64 / 6.0).atan();
        let lowest = pitch + 30f64.to_radians();
        let expected = 1.7 / lowest.sin() * (lowest - pitch).cos();
        assert!((a - expected).abs() < 0.02 * expected, "{a} vs {expected}");
        assert!(b > 5e3, "{b}");
        // A box behind the eye is not seen at all; one around the eye starts at the near plane.
        assert!(f.range_over_box(DVec3::new(-1.0, 0.0, 1.0), DVec3::new(1.0, 1.0, 2.0), &near, depth).is_none());
        let (a, _) = f.range_over_box(DVec3::splat(-1.0), DVec3::splat(3.0), &near, depth).unwrap();
        assert!((a - 0.1).abs() < 1e-9, "{a}");
    }

    #[test]
    fn projection_maps_primary_ray_back_to_its_pixel_centre() {
        let cam = camera();
        let vp = cam.projection() * cam.view();
        for (px, py) in [(0, 0), (63, 47), (10, 30)] {
            let dir = cam.primary_ray(px, py).as_dvec3();
            let p = cam.position + dir * 7.5;
            let clip = vp * p.extend(1.0);
            let ndc = clip.truncate() / clip.w;
            let u = (ndc.x + 1.0) * 0.5 * 64.0;
            let v = (ndc.y + 1.0) * 0.5 * 48.0;
            assert!((u - (px as f64 + 0.5)).abs() < 1e-5, "u {u} for px {px}");
            assert!((v - (py as f64 + 0.5)).abs() < 1e-5, "v {v} for py {py}");
            // The ray is f32, so pixel positions agree to ~1e-6 px. Reversed Z: depth is near / view distance.
            let expect = cam.near / (p - cam.position).dot(cam.forward);
            assert!((ndc.z - expect).abs() < 1e-9);
        }
    }

    #[test]
    fn frustum_holds_what_the_camera_sees_and_nothing_behind_it() {
        let cam = camera();
        let f = cam.frustum();
        for (px, py) in [(0, 0), (63, 47), (10, 30), (32, 24)] {
            let p = cam.position + cam.primary_ray(px, py).as_dvec3() * 50.0;
            assert!(f.contains(p), "pixel ({px}, {py})");
        }
        assert!(!f.contains(cam.position - cam.forward * 5.0));
        let behind = cam.position - cam.forward * 10.0;
        assert!(!f.intersects_box(behind - DVec3::ONE, behind + DVec3::ONE));
        let ahead = cam.position + cam.forward * 10.0;
        assert!(f.intersects_box(ahead - DVec3::ONE, ahead + DVec3::ONE));
    }

    #[test]
    fn points_at_infinity_project_to_depth_zero_and_are_not_clipped() {
        // Shadow volumes extrude to w = 0. With reversed Z and an infinite far plane the clip
        // z of such a point is exactly 0 whatever its direction, so 0 <= z <= w holds for every
        // direction in front of the camera: nothing is clipped, no epsilon is needed.
        let cam = camera();
        let vp = cam.projection() * cam.view();
        for d in [DVec3::new(0.3, -1.0, 0.2), cam.forward, cam.forward + cam.right * 0.4] {
            let clip = vp * d.extend(0.0);
            assert_eq!(clip.z, 0.0, "direction {d}");
            if d.dot(cam.forward) > 0.0 {
                assert!(clip.w > 0.0 && clip.z <= clip.w);
            }
        }
        // In f32, as the GPU computes it, too.
        let vp32 = cam.view_projection();
        let clip = vp32 * glam::Vec4::new(0.3, -1.0, 0.2, 0.0);
        assert_eq!(clip.z, 0.0);
    }
}

#[cfg(test)]
mod straight_up_and_down {
    use crate::camera::*;
    use crate::scene::description::CameraDesc;

    #[test]
    fn camera_looking_straight_down_or_up_has_a_finite_orthonormal_frame() {
        for target in [[0.0, -10.0, 0.0], [0.0, 10.0, 0.0]] {
            let desc = CameraDesc {
                position: [0.0, 0.0, 0.0],
                target,
                vfov_deg: 40.0,
                intrinsics: None,
                near_m: None,
                gltf_camera: None,
            };
            let c = Camera::from_desc(&desc, 32, 32).unwrap();
            for v in [c.forward, c.right, c.up] {
                assert!(v.is_finite() && (v.length() - 1.0).abs() < 1e-12);
            }
            assert!(c.forward.dot(c.right).abs() < 1e-12 && c.forward.dot(c.up).abs() < 1e-12);
            assert!(c.view_projection().is_finite());
        }
    }
}
