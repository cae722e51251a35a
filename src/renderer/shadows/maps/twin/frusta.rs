//! The coherent formula for shadow maps: the sun's orthographic frusta computed from the sun
//! direction and the bounds of the casters and of the receivers the camera sees, so nobody
//! places a shadow camera by hand. Cascades split the view's depth range by the practical
//! scheme (Zhang et al., GPU Gems 3 ch. 10) and each is fitted to its slice; stable cascades
//! quantise the slice's bounding-sphere radius and snap the origin to whole texels with a
//! constant up vector, so edges do not shimmer as the camera moves.

use glam::{DMat4, DVec3, Vec3};

use crate::camera::Camera;

/// The sun's light-space axes: `right`, `up` across the map, `towards_sun` along it. The up
/// vector is a constant of the scene (world +Y projected, or -Z with the sun near the zenith),
/// never the camera's, so the map's texel grid does not turn with the view.
#[derive(Debug, Clone, Copy)]
pub struct LightBasis {
    pub right: DVec3,
    pub up: DVec3,
    pub towards_sun: DVec3,
}

impl LightBasis {
    pub fn new(to_sun: Vec3) -> Self {
        let l = to_sun.as_dvec3().normalize();
        let reference = if l.y.abs() < 0.99 { DVec3::Y } else { DVec3::NEG_Z };
        let right = reference.cross(l).normalize();
        let up = l.cross(right);
        LightBasis { right, up, towards_sun: l }
    }

    /// World to light space: (x across, y across, z towards the sun).
    pub fn to_light(&self, p: DVec3) -> DVec3 {
        DVec3::new(p.dot(self.right), p.dot(self.up), p.dot(self.towards_sun))
    }

    pub fn to_world(&self, q: DVec3) -> DVec3 {
        self.right * q.x + self.up * q.y + self.towards_sun * q.z
    }
}

/// One orthographic shadow frustum in light space: x and y in `lo.xy..hi.xy`, depth from
/// `hi.z` (nearest the sun) down to `lo.z`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightFrustum {
    pub lo: DVec3,
    pub hi: DVec3,
}

impl LightFrustum {
    /// World metres per texel across a map of `resolution` texels (the larger side).
    pub fn texel_m(&self, resolution: u32) -> f64 {
        (self.hi.x - self.lo.x).max(self.hi.y - self.lo.y) / resolution as f64
    }

    /// World to the map's normalised coordinates: u, v in 0..1 across, depth 0 at the sun's
    /// side (`hi.z`) to 1 at `lo.z`.
    pub fn world_to_map(&self, basis: &LightBasis) -> DMat4 {
        let (r, u, l) = (basis.right, basis.up, basis.towards_sun);
        let sx = 1.0 / (self.hi.x - self.lo.x);
        let sy = 1.0 / (self.hi.y - self.lo.y);
        let sz = 1.0 / (self.hi.z - self.lo.z).max(1e-9);
        #[rustfmt::skip]
        let m = DMat4::from_cols_array(&[
            r.x * sx, u.x * sy, -l.x * sz, 0.0,
            r.y * sx, u.y * sy, -l.y * sz, 0.0,
            r.z * sx, u.z * sy, -l.z * sz, 0.0,
            -self.lo.x * sx, -self.lo.y * sy, self.hi.z * sz, 1.0,
        ]);
        m
    }

    pub fn contains(&self, q: DVec3) -> bool {
        q.cmpge(self.lo).all() && q.cmple(self.hi).all()
    }
}

/// Split distances of `cascades` slices of [near, far]: C_i = λ n (f/n)^(i/m) + (1 - λ)(n +
/// (f - n) i/m), the practical split scheme (λ = 1 logarithmic, 0 uniform).
pub fn practical_splits(near: f64, far: f64, cascades: u32, lambda: f64) -> Vec<f64> {
    let m = cascades.max(1) as f64;
    (0..=cascades.max(1))
        .map(|i| {
            let t = i as f64 / m;
            lambda * near * (far / near).powf(t) + (1.0 - lambda) * (near + (far - near) * t)
        })
        .collect()
}

/// The practical split's default blend for a view from `near` to `far`: 0.85, unless the
/// uniform part would put the first split past twice the logarithmic one; then the largest
/// uniform weight that keeps it there. Long views want logarithmic splits (0.1 m to 5 km at
/// 0.85 puts the first split at 189 m, its texels 15 cm wide), short ones keep the 0.85.
pub fn auto_lambda(near: f64, far: f64, cascades: u32) -> f64 {
    let m = cascades.max(1) as f64;
    let log = near * (far / near).powf(1.0 / m);
    let uniform = near + (far - near) / m;
    if uniform <= log * 2.0 {
        return 0.85;
    }
    // λ log + (1 - λ) uniform = 2 log.
    let weight = (log / (uniform - log)).min(0.15);
    1.0 - weight
}

/// Corners of the camera's view frustum between distances `d0` and `d1` along the optical axis.
pub fn slice_corners(camera: &Camera, d0: f64, d1: f64) -> [DVec3; 8] {
    let (w, h) = (camera.width as f64, camera.height as f64);
    let dir = |u: f64, v: f64| {
        camera.forward + (u - camera.cx) / camera.fx * camera.right - (v - camera.cy) / camera.fy * camera.up
    };
    let rays = [dir(0.0, 0.0), dir(w, 0.0), dir(0.0, h), dir(w, h)];
    let mut out = [DVec3::ZERO; 8];
    for (k, r) in rays.iter().enumerate() {
        // `r` has unit length along the optical axis, so distance d along it is r * d.
        out[k] = camera.position + *r * d0;
        out[k + 4] = camera.position + *r * d1;
    }
    out
}

/// Bounds of points in light space.
fn light_bounds(basis: &LightBasis, points: impl IntoIterator<Item = DVec3>) -> (DVec3, DVec3) {
    points.into_iter().fold((DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)), |(lo, hi), p| {
        let q = basis.to_light(p);
        (lo.min(q), hi.max(q))
    })
}

fn box_corners(lo: DVec3, hi: DVec3) -> [DVec3; 8] {
    std::array::from_fn(|i| {
        DVec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

/// What a frame's shadow frusta are fitted to.
#[derive(Debug, Clone)]
pub struct FitInput {
    pub to_sun: Vec3,
    /// World bounds of each caster.
    pub casters: Vec<(Vec3, Vec3)>,
    /// World bounds of the receivers the camera can see.
    pub receivers: (Vec3, Vec3),
    /// The range of view depths over the parts of those receivers inside the view volume
    /// (`Frustum::range_over_box` per receiver), where the splits begin and end.
    pub view_depths: Option<(f64, f64)>,
}

/// A fitted frame: the frusta (one per cascade), their split distances along the view, and
/// which casters could shadow something each can see.
#[derive(Debug, Clone)]
pub struct Fitted {
    pub basis: LightBasis,
    pub cascades: Vec<LightFrustum>,
    /// Split distances along the optical axis (cascades + 1 values).
    pub splits: Vec<f64>,
    /// Per cascade, per caster: does it cast into the cascade.
    pub casters_in: Vec<Vec<bool>>,
}

impl Fitted {
    /// Casters no cascade needs (culled before rendering the maps).
    pub fn culled(&self) -> usize {
        let n = self.casters_in.first().map_or(0, |c| c.len());
        (0..n).filter(|&k| !self.casters_in.iter().any(|c| c[k])).count()
    }
}

/// Settings of the fit.
#[derive(Debug, Clone, Copy)]
pub struct FitSettings {
    pub cascades: u32,
    /// None: `auto_lambda`.
    pub lambda: Option<f64>,
    pub resolution: u32,
    /// Quantise radii and snap origins to texels (no shimmer as the camera moves).
    pub stable: bool,
    /// The farthest the view's shadows reach (metres along the optical axis).
    pub max_distance: f64,
}

/// Fits the cascades for a camera. The view's far end is where the receivers in view end (or
/// `max_distance`); each cascade covers its slice of the view clipped to the receivers, and
/// reaches up the sun's direction to the highest caster that can shadow that region.
pub fn fit(camera: &Camera, input: &FitInput, settings: &FitSettings) -> Fitted {
    let basis = LightBasis::new(input.to_sun);
    let (r_lo, r_hi) = (input.receivers.0.as_dvec3(), input.receivers.1.as_dvec3());
    // The splits run over the view depths where visible receivers are: from the nearest one
    // (not the near plane, which may be far in front of anything) to the farthest, or
    // `max_distance`.
    let near_plane = camera.near.max(1e-3);
    let (nearest, farthest) = input.view_depths.unwrap_or((near_plane, settings.max_distance));
    let near = nearest.max(near_plane).min(settings.max_distance * 0.5);
    let far = farthest.min(settings.max_distance).max(near * 2.0);
    let lambda = settings.lambda.unwrap_or_else(|| auto_lambda(near, far, settings.cascades));
    let splits = practical_splits(near, far, settings.cascades, lambda);
    let mut cascades = Vec::new();
    let mut casters_in = Vec::new();
    for i in 0..settings.cascades.max(1) as usize {
        let corners = slice_corners(camera, splits[i], splits[i + 1]);
        let (mut lo, mut hi) = if settings.stable {
            // The slice's bounding sphere: the same size whatever the camera's rotation.
            let centre = corners.iter().copied().sum::<DVec3>() / 8.0;
            let radius = corners.iter().map(|c| (*c - centre).length()).fold(0.0, f64::max);
            let radius = (radius * 16.0).ceil() / 16.0;
            let c = basis.to_light(centre);
            let texel = 2.0 * radius / settings.resolution as f64;
            // Snap the origin to whole texels of the world-fixed grid.
            let (x, y) = ((c.x / texel).floor() * texel, (c.y / texel).floor() * texel);
            (DVec3::new(x - radius, y - radius, f64::MAX), DVec3::new(x + radius, y + radius, f64::MIN))
        } else {
            let (lo, hi) = light_bounds(&basis, corners);
            (DVec3::new(lo.x, lo.y, f64::MAX), DVec3::new(hi.x, hi.y, f64::MIN))
        };
        // Depth: the receivers this slice can see, then every caster above them. Visible
        // receivers lie in both the receivers' box and the slice, so their light depths lie in
        // both ranges; taking the whole box instead would stretch a near cascade's depth over
        // a 10 km ground and leave the moments and biases of its small casters no precision.
        let (rl, rh) = light_bounds(&basis, box_corners(r_lo, r_hi));
        let (sl, sh) = light_bounds(&basis, corners);
        let (deepest, highest) = match (rl.z.max(sl.z), rh.z.min(sh.z)) {
            (d, h) if d <= h => (d, h),
            _ => (rl.z, rh.z),
        };
        let mut inside = Vec::with_capacity(input.casters.len());
        // Where shadows can fall in this cascade: in light space a caster's shadow lies within
        // its own footprint across the map.
        let mut footprint = (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN));
        for &(c_lo, c_hi) in &input.casters {
            let (cl, ch) = light_bounds(&basis, box_corners(c_lo.as_dvec3(), c_hi.as_dvec3()));
            // It can shadow the cascade if its footprint overlaps and it lies on the sun's side
            // of the receivers' deepest point.
            let overlaps = cl.x <= hi.x && ch.x >= lo.x && cl.y <= hi.y && ch.y >= lo.y && ch.z >= deepest;
            if overlaps {
                footprint.0 = footprint.0.min(cl);
                footprint.1 = footprint.1.max(ch);
            }
            inside.push(overlaps);
        }
        lo.z = lo.z.min(deepest);
        hi.z = hi.z.max(highest).max(footprint.1.z);
        if inside.iter().any(|&c| c) {
            focus(&mut lo, &mut hi, footprint, settings);
            // Depth: no receiver across the focused map lies deeper than the lowest receivers'
            // height does at the map's corners, and none of those deeper than that can be seen
            // or shadowed there. Over a view to the horizon this is metres where the slice's
            // receivers span kilometres, and moments and biases keep their precision.
            if let Some(ground) = ground_depth_over(&basis, &lo, &hi, r_lo.y) {
                lo.z = lo.z.max(ground.min(hi.z - 1e-3));
            }
        }
        // A margin so nothing sits exactly on the depth range's ends.
        let margin = 1e-3 * (hi.z - lo.z).abs().max(1.0);
        lo.z -= margin;
        hi.z += margin;
        cascades.push(LightFrustum { lo, hi });
        casters_in.push(inside);
    }
    Fitted { basis, cascades, splits, casters_in }
}

/// The deepest light depth the plane y = `ground_y` reaches over the map's extent `lo..hi`
/// across (at its corners); None for a sun too low for a bound of any use.
fn ground_depth_over(basis: &LightBasis, lo: &DVec3, hi: &DVec3, ground_y: f64) -> Option<f64> {
    let (r, u, l) = (basis.right, basis.up, basis.towards_sun);
    if l.y < 1e-2 {
        return None;
    }
    // A light-space point (x, y, z) is at height r.y x + u.y y + l.y z.
    let corners = [(lo.x, lo.y), (lo.x, hi.y), (hi.x, lo.y), (hi.x, hi.y)];
    Some(corners.iter().map(|&(x, y)| (ground_y - r.y * x - u.y * y) / l.y).fold(f64::MAX, f64::min))
}

/// Narrows a frustum's extent across the map to where shadows can fall (`footprint`, the
/// casters' light-space bounds), with a margin of 8 texels for filters, and keeps a stable
/// cascade stable: its side quantised, its origin snapped to whole texels.
fn focus(lo: &mut DVec3, hi: &mut DVec3, footprint: (DVec3, DVec3), settings: &FitSettings) {
    let (f_lo, f_hi) = footprint;
    // A stable cascade keeps its size whatever the camera does: it narrows to the footprint
    // only when the footprint lies wholly inside its slice's square, so that the size is the
    // casters' alone (an intersection with the slice would change size as the camera moves,
    // and its texels would crawl).
    if settings.stable && !(f_lo.x >= lo.x && f_lo.y >= lo.y && f_hi.x <= hi.x && f_hi.y <= hi.y) {
        return;
    }
    let mut n_lo = DVec3::new(lo.x.max(f_lo.x), lo.y.max(f_lo.y), lo.z);
    let mut n_hi = DVec3::new(hi.x.min(f_hi.x), hi.y.min(f_hi.y), hi.z);
    if n_lo.x >= n_hi.x || n_lo.y >= n_hi.y {
        return;
    }
    let res = settings.resolution.max(16) as f64;
    let side = (n_hi.x - n_lo.x).max(n_hi.y - n_lo.y) * res / (res - 16.0);
    let margin = 8.0 * side / res;
    n_lo -= DVec3::new(margin, margin, 0.0);
    n_hi += DVec3::new(margin, margin, 0.0);
    if settings.stable {
        // A square of quantised side on the world-fixed texel grid, so the map's texels do
        // not move as the view does.
        let side = ((n_hi.x - n_lo.x).max(n_hi.y - n_lo.y) * 16.0).ceil() / 16.0;
        let texel = side / res;
        let (x, y) = ((n_lo.x / texel).floor() * texel, (n_lo.y / texel).floor() * texel);
        n_lo = DVec3::new(x, y, lo.z);
        n_hi = DVec3::new(x + side, y + side, hi.z);
    }
    // Only ever narrower: a focus that would widen the slice's extent keeps the slice's.
    if n_hi.x - n_lo.x < hi.x - lo.x || n_hi.y - n_lo.y < hi.y - lo.y {
        *lo = n_lo;
        *hi = n_hi;
    }
}

#[cfg(test)]
mod tests {
    use crate::renderer::shadows::maps::twin::frusta::*;
    use crate::scene::description::CameraDesc;

    fn camera(at: [f64; 3], target: [f64; 3]) -> Camera {
        let desc =
            CameraDesc { position: at, target, vfov_deg: 50.0, intrinsics: None, near_m: Some(0.1), gltf_camera: None };
        Camera::from_desc(&desc, 320, 180).unwrap()
    }

    #[test]
    fn practical_splits_run_from_near_to_far_between_uniform_and_logarithmic() {
        let s = practical_splits(0.1, 5000.0, 4, 0.9);
        assert_eq!(s.len(), 5);
        assert!((s[0] - 0.1).abs() < 1e-12 && (s[4] - 5000.0).abs() < 1e-9);
        assert!(s.windows(2).all(|w| w[1] > w[0]));
        let log = practical_splits(0.1, 5000.0, 4, 1.0);
        // Long views get nearly logarithmic splits by default, short ones keep 0.85.
        let auto = practical_splits(0.1, 5000.0, 4, auto_lambda(0.1, 5000.0, 4));
        assert!((auto[1] - 2.0 * log[1]).abs() < 1e-9, "{auto:?}");
        assert_eq!(auto_lambda(5.0, 40.0, 4), 0.85);
        let uni = practical_splits(0.1, 5000.0, 4, 0.0);
        assert!(log[1] < s[1] && s[1] < uni[1]);
    }

    #[test]
    fn the_map_transform_sends_the_frustum_to_the_unit_cube() {
        let b = LightBasis::new(Vec3::new(0.3, 0.8, -0.2));
        let f = LightFrustum { lo: DVec3::new(-3.0, -2.0, -5.0), hi: DVec3::new(4.0, 6.0, 9.0) };
        let m = f.world_to_map(&b);
        let corner = b.to_world(DVec3::new(-3.0, -2.0, 9.0));
        let q = m.transform_point3(corner);
        assert!(q.length() < 1e-9, "{q}");
        let q = m.transform_point3(b.to_world(DVec3::new(4.0, 6.0, -5.0)));
        assert!((q - DVec3::ONE).length() < 1e-9, "{q}");
    }

    #[test]
    fn stable_cascades_keep_their_size_and_move_by_whole_texels() {
        let input = FitInput {
            to_sun: Vec3::new(0.4, 0.8, 0.3),
            casters: vec![(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 3.0, 1.0))],
            receivers: (Vec3::new(-50.0, 0.0, -50.0), Vec3::new(50.0, 3.0, 50.0)),
            view_depths: None,
        };
        let s = FitSettings { cascades: 3, lambda: Some(0.8), resolution: 1024, stable: true, max_distance: 1000.0 };
        let a = fit(&camera([10.0, 4.0, 12.0], [0.0, 1.0, 0.0]), &input, &s);
        let b = fit(&camera([10.013, 4.0, 12.007], [0.013, 1.0, 0.007]), &input, &s);
        for (ca, cb) in a.cascades.iter().zip(&b.cascades) {
            let (wa, wb) = (ca.hi.x - ca.lo.x, cb.hi.x - cb.lo.x);
            assert!((wa - wb).abs() < 1e-9, "size changed: {wa} {wb}");
            let texel = ca.texel_m(1024);
            let shift = (cb.lo.x - ca.lo.x) / texel;
            assert!((shift - shift.round()).abs() < 1e-6, "moved by {shift} texels");
        }
        assert_eq!(a.culled(), 0);
    }

    #[test]
    fn a_caster_far_from_the_view_is_culled() {
        let input = FitInput {
            to_sun: Vec3::new(0.0, 1.0, 0.2),
            casters: vec![
                (Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 3.0, 1.0)),
                (Vec3::new(400.0, 0.0, 400.0), Vec3::new(402.0, 3.0, 402.0)),
            ],
            receivers: (Vec3::new(-20.0, 0.0, -20.0), Vec3::new(20.0, 3.0, 20.0)),
            view_depths: None,
        };
        let s = FitSettings { cascades: 2, lambda: Some(0.8), resolution: 1024, stable: false, max_distance: 1000.0 };
        let f = fit(&camera([10.0, 4.0, 12.0], [0.0, 1.0, 0.0]), &input, &s);
        assert_eq!(f.culled(), 1);
        assert!(f.casters_in.iter().any(|c| c[0]));
    }

    #[test]
    fn a_single_map_is_focused_on_its_casters_footprint_and_reaches_the_ground_under_it() {
        // A 2 m post in a view over 2 km of ground: the slice is kilometres wide, the shadow
        // a few metres.
        let input = FitInput {
            to_sun: Vec3::new(0.3, 0.8, 0.2),
            casters: vec![(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 2.0, 1.0))],
            receivers: (Vec3::new(-1000.0, 0.0, -1000.0), Vec3::new(1000.0, 2.0, 1000.0)),
            view_depths: None,
        };
        let s = FitSettings { cascades: 1, lambda: Some(0.8), resolution: 1024, stable: false, max_distance: 2000.0 };
        let f = fit(&camera([0.0, 1.7, 30.0], [0.0, 0.0, 0.0]), &input, &s);
        let k = f.cascades[0];
        let (lo, hi) = (k.lo, k.hi);
        assert!(hi.x - lo.x < 6.0 && hi.y - lo.y < 6.0, "not focused: {lo} .. {hi}");
        // Every corner of the caster and every ground point in its shadow lies in the frustum.
        let b = f.basis;
        for i in 0..8 {
            let c = Vec3::new([-1.0, 1.0][i & 1], [0.0, 2.0][(i >> 1) & 1], [-1.0, 1.0][(i >> 2) & 1]).as_dvec3();
            assert!(k.contains(b.to_light(c)), "caster corner {c}");
            // Where the sun's ray through the corner meets the ground.
            let l = b.towards_sun;
            let on_ground = c - l * (c.y / l.y);
            assert!(k.contains(b.to_light(on_ground)), "its shadow on the ground {on_ground}");
        }
    }
}
