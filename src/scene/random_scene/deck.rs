//! The deck family: a camera standing 10-50 m up, on a deck behind a railing of thin bars or
//! on a roof behind a parapet with posts and wires, a bracket a hand's width in front of the
//! lens, and a city of blocks from 40 m out to 5 km. The shadows of casters 1-10 cm across fall
//! on the deck a few metres from the camera while the view reaches kilometres: a map whose
//! texels are sized for the city cannot resolve them, cascades can.

use glam::{Mat4, Vec3};

use crate::scene::generate::append_box;
use crate::scene::geometry::MeshData;
use crate::scene::random_scene::{assemble, CameraKind, Family, RandomScene, Rng, View};
use crate::scene::SceneError;

/// The city's blocks: how many, and the band of distances they stand in.
const CITY_BLOCKS: usize = 260;
const CITY_NEAREST_M: f32 = 40.0;
const CITY_FARTHEST_M: f32 = 5000.0;

/// What stands along the deck's edges.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EdgeKind {
    /// Posts, balusters, a rail and a wire: a deck's railing.
    Railing,
    /// A solid low wall with posts, a rail and a wire over it: a roof's parapet.
    Parapet,
}

/// The deck's edge and the sizes of its thin casters (metres across).
#[derive(Debug, Clone, Copy)]
pub struct Edge {
    pub kind: EdgeKind,
    pub post_m: f32,
    /// Balusters (railing) or the wire (parapet): the thinnest bars.
    pub thinnest_m: f32,
    pub bracket_m: f32,
    pub bracket_distance_m: f32,
}

impl Edge {
    pub fn describe(&self) -> String {
        format!(
            "{:?} (posts {:.0} mm, thinnest {:.0} mm), bracket {:.0} mm at {:.2} m",
            self.kind,
            1000.0 * self.post_m,
            1000.0 * self.thinnest_m,
            1000.0 * self.bracket_m,
            self.bracket_distance_m
        )
    }
}

/// The camera's frame on the deck: `forward` over the edge, `right` along it (both level).
#[derive(Clone, Copy)]
struct Frame {
    origin: Vec3,
    forward: Vec3,
    right: Vec3,
}

impl Frame {
    /// A point `f` metres forward, `r` right and `up` metres above the frame's origin.
    fn at(&self, f: f32, r: f32, up: f32) -> Vec3 {
        self.origin + self.forward * f + self.right * r + Vec3::Y * up
    }
}

/// A box of `size` (along forward, up, right) with its centre at `centre`, turned with the
/// frame.
fn oriented_box(mesh: &mut MeshData, frame: &Frame, centre: Vec3, size: Vec3) {
    let mut local = MeshData::default();
    append_box(&mut local, -0.5 * size, size, Vec3::splat(0.6));
    let turn =
        Mat4::from_cols(frame.forward.extend(0.0), Vec3::Y.extend(0.0), frame.right.extend(0.0), centre.extend(1.0));
    let base = mesh.positions.len() as u32;
    mesh.positions.extend(local.positions.iter().map(|p| turn.transform_point3(*p)));
    mesh.normals.extend(local.normals.iter().map(|n| turn.transform_vector3(*n).normalize()));
    mesh.albedo.extend(local.albedo);
    mesh.indices.extend(local.indices.iter().map(|i| base + i));
}

/// The deck family's scene of `seed`.
pub(super) fn deck_scene(seed: u64, width: u32, height: u32) -> Result<RandomScene, SceneError> {
    let mut rng = Rng::new(seed ^ 0xdec4);
    let on_roof = rng.pick(2) == 1;
    let heading = rng.range(0.0, std::f32::consts::TAU);
    let forward = Vec3::new(heading.sin(), 0.0, -heading.cos());
    let right = forward.cross(Vec3::Y).normalize();
    let deck_height = rng.range(8.5, 48.0);
    // The camera stands `back` metres behind the edge it looks over.
    let back = rng.range(3.0, 10.0);
    let deck = Frame { origin: Vec3::new(0.0, deck_height, 0.0), forward, right };
    let (half_width, behind) = (rng.range(8.0, 15.0), rng.range(6.0, 12.0));

    // The building under the deck: its roof is the deck.
    let mut building = MeshData::default();
    let depth = back + behind;
    oriented_box(
        &mut building,
        &deck,
        deck.at(0.5 * (back - behind), 0.0, -0.5 * deck_height),
        Vec3::new(depth, deck_height, 2.0 * half_width),
    );

    // Along the front edge and both side edges: the railing or the parapet.
    let mut edge = MeshData::default();
    let rail_height = 1.1;
    let edges: [(Vec3, Vec3, f32); 3] = [
        (deck.at(back, -half_width, 0.0), right, 2.0 * half_width),
        (deck.at(back, -half_width, 0.0), -forward, depth),
        (deck.at(back, half_width, 0.0), -forward, depth),
    ];
    let post = rng.range(0.04, 0.10);
    let post_spacing = rng.range(1.0, 2.0);
    let baluster = rng.range(0.012, 0.03);
    let baluster_spacing = rng.range(0.12, 0.25);
    let rail = rng.range(0.03, 0.08);
    let wire = rng.range(0.01, 0.02);
    let parapet_height = rng.range(0.5, 0.9);
    for (start, along, length) in edges {
        let line = Frame { origin: start, forward: along, right: along.cross(Vec3::Y).normalize() };
        let inward = -line.right;
        let bar = |mesh: &mut MeshData, s: f32, w: f32, h: f32, y: f32| {
            oriented_box(mesh, &line, line.at(s, 0.0, y + 0.5 * h) + inward * 0.5 * w, Vec3::new(w, h, w));
        };
        // Posts over the whole edge, and a rail along it.
        let posts = (length / post_spacing).floor() as u32 + 1;
        for k in 0..posts {
            bar(&mut edge, (k as f32 * post_spacing).min(length - 0.5 * post), post, rail_height, 0.0);
        }
        let run = |mesh: &mut MeshData, y: f32, w: f32| {
            oriented_box(mesh, &line, line.at(0.5 * length, 0.0, y) + inward * 0.5 * w, Vec3::new(length, w, w));
        };
        run(&mut edge, rail_height - 0.5 * rail, rail);
        if on_roof {
            // A solid parapet, a wire along the posts over it.
            let thick = 0.2;
            oriented_box(
                &mut edge,
                &line,
                line.at(0.5 * length, 0.0, 0.5 * parapet_height) + inward * 0.5 * thick,
                Vec3::new(length, parapet_height, thick),
            );
            run(&mut edge, parapet_height + 0.5 * (rail_height - parapet_height), wire);
        } else {
            // Balusters between the posts, a wire half way up.
            let count = (length / baluster_spacing).floor() as u32;
            for k in 1..count {
                bar(&mut edge, k as f32 * baluster_spacing, baluster, rail_height - rail, 0.0);
            }
            run(&mut edge, 0.5 * rail_height, wire);
        }
    }

    // The camera, 1.6 m above the deck, looks over the edge and down at the deck and the city.
    let eye = deck.at(0.0, rng.range(-0.3, 0.3) * half_width, 1.6);
    let pitch = rng.range(10f32, 24.0).to_radians();
    let look = forward * pitch.cos() - Vec3::Y * pitch.sin();
    let target = eye + look * 10.0;
    let vfov_deg = rng.range(55.0, 70.0);
    // The bracket: a bar across the lower part of the view, a hand's width in front of the lens.
    let mut bracket = MeshData::default();
    let gap = rng.range(0.15, 0.45);
    let bracket_width = rng.range(0.02, 0.04);
    let lens = Frame { origin: eye, forward, right };
    let below = (pitch + 0.75 * (0.5 * vfov_deg).to_radians()).tan() * gap;
    let aside = rng.range(-0.3, 0.3) * gap;
    oriented_box(&mut bracket, &lens, lens.at(gap, aside, -below), Vec3::new(bracket_width, bracket_width, 0.3));

    // The city: blocks in the view's wedge, spread evenly in the logarithm of distance.
    let mut city = MeshData::default();
    for _ in 0..CITY_BLOCKS {
        let t = rng.range(0.0, 1.0);
        let distance = CITY_NEAREST_M * (CITY_FARTHEST_M / CITY_NEAREST_M).powf(t);
        let bearing = rng.range(-1.0, 1.0);
        let side = rng.range(8.0, 25.0) * (1.0 + distance / 1000.0);
        let tall = rng.range(5.0, 60.0);
        let ground_frame = Frame { origin: Vec3::ZERO, forward, right };
        let centre = ground_frame.at(distance * bearing.cos(), distance * bearing.sin(), 0.5 * tall);
        oriented_box(&mut city, &ground_frame, centre, Vec3::new(side, tall, side * rng.range(0.6, 1.6)));
    }

    // The sun 20-110° to one side of the view's heading: the edges' thin casters throw their
    // shadows across the deck in view, and the city's faces in view are partly sunlit.
    let elevation = rng.range(12f32, 60.0).to_radians();
    let turn = rng.range(20f32, 110.0).to_radians() * if rng.pick(2) == 0 { 1.0 } else { -1.0 };
    let level = forward * turn.cos() + right * turn.sin();
    let to_sun = level * elevation.cos() + Vec3::Y * elevation.sin();

    let view = View { eye, target, vfov_deg, near: 0.1, ground: 12_000.0, width, height, max_distance_m: Some(6000.0) };
    let edge_kind = if on_roof { EdgeKind::Parapet } else { EdgeKind::Railing };
    let objects = vec![
        ("building".to_string(), building, Mat4::IDENTITY),
        (format!("{edge_kind:?}").to_lowercase(), edge, Mat4::IDENTITY),
        ("bracket".to_string(), bracket, Mat4::IDENTITY),
        ("city".to_string(), city, Mat4::IDENTITY),
    ];
    let scene = assemble(seed, to_sun, &view, &objects)?;
    let edge = Edge {
        kind: edge_kind,
        post_m: post,
        thinnest_m: if on_roof { wire } else { baluster.min(wire) },
        bracket_m: bracket_width,
        bracket_distance_m: gap,
    };
    Ok(RandomScene {
        seed,
        family: Family::Deck,
        edge: Some(edge),
        scene,
        casters: Vec::new(),
        camera: CameraKind::Far,
        sun_elevation_deg: elevation.to_degrees(),
    })
}

#[cfg(test)]
mod tests {
    use crate::scene::random_scene::deck::*;

    #[test]
    fn deck_scenes_put_a_high_camera_over_thin_casters_and_a_city_out_to_5_km() {
        for seed in 0..12 {
            let s = deck_scene(seed, 64, 36).unwrap();
            let eye = s.scene.camera.position;
            assert!((10.0..=50.0).contains(&eye.y), "{}: eye {eye}", s.describe());
            let (lo, hi) = s.scene.geometry.bounds();
            assert!(lo.y >= -1e-3, "{}: below the ground", s.describe());
            // The city reaches 5 km (each block's centre at most that far, its side beyond).
            let reach = (hi.x.abs().max(lo.x.abs())).max(hi.z.abs().max(lo.z.abs()));
            assert!(reach > 2500.0, "{}: the city reaches {reach} m", s.describe());
            assert!(s.scene.file.shadows.max_distance_m >= 5000.0);
            // The edge's thin casters are 1-10 cm across.
            let edge = s.edge.unwrap();
            assert!(s.scene.geometry.objects.iter().any(|o| o.name == "railing" || o.name == "parapet"));
            for m in [edge.post_m, edge.thinnest_m, edge.bracket_m] {
                assert!((0.01..=0.1).contains(&m), "{}", s.describe());
            }
            assert!(s.sun_elevation_deg >= 12.0 && s.sun_elevation_deg <= 60.0);
        }
        let kinds: Vec<EdgeKind> = (0..12).map(|s| deck_scene(s, 8, 8).unwrap().edge.unwrap().kind).collect();
        assert!(kinds.contains(&EdgeKind::Railing) && kinds.contains(&EdgeKind::Parapet), "{kinds:?}");
    }
}
