//! A caster beyond a shadow map's reach gets a warning that names it, its distance and the key
//! to change; one within reach, or under shadow volumes (no reach), gets none.

#[path = "../common/mod.rs"]
mod common;

use common::cases::{cuboid, Case, Object};
use daylit::renderer::shadows::maps::reach::beyond_reach;
use daylit::scene::ShadowTechnique;
use glam::Vec3;

fn scene(distance: f64, technique: ShadowTechnique) -> daylit::scene::Scene {
    // Looking along -z from the origin; the tower stands `distance` metres ahead.
    let mut case = Case::new([0.0, 2.0, 0.0], [0.0, 2.0, -10.0], Vec3::new(0.3, 0.8, 0.4));
    case.ground = None;
    let tower = cuboid(Vec3::new(-5.0, 0.0, -distance as f32 - 10.0), Vec3::new(10.0, 40.0, 10.0));
    case.objects.push(Object::caster("tower", tower));
    let mut s = case.scene();
    s.file.shadows.technique = technique;
    s
}

#[test]
fn a_caster_beyond_the_maps_reach_is_named_with_its_distance_and_the_key() {
    let far = scene(4000.0, ShadowTechnique::Csm);
    let max = far.file.shadows.max_distance_m;
    assert!(max < 4000.0, "the default reach ({max} m) is shorter than the tower's distance");
    let w = beyond_reach(&far);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("object 'tower' is 4000 m along the view") && w[0].contains("csm"), "{}", w[0]);
    assert!(w[0].contains("max_distance_m") && w[0].contains("4411"), "{}", w[0]);
    // Every map technique has the reach; volumes and no shadows do not.
    assert_eq!(beyond_reach(&scene(4000.0, ShadowTechnique::Ssm)).len(), 1);
    assert!(beyond_reach(&scene(4000.0, ShadowTechnique::Volumes)).is_empty());
    assert!(beyond_reach(&scene(4000.0, ShadowTechnique::None)).is_empty());
    // Within reach: nothing to say. Raised reach: nothing either.
    assert!(beyond_reach(&scene(50.0, ShadowTechnique::Csm)).is_empty());
    let mut raised = scene(4000.0, ShadowTechnique::Csm);
    raised.file.shadows.max_distance_m = 5000.0;
    assert!(beyond_reach(&raised).is_empty());
    // Behind the camera: not seen, not warned about.
    let mut behind = scene(4000.0, ShadowTechnique::Csm);
    behind.camera = daylit::camera::Camera::from_desc(
        &daylit::scene::description::CameraDesc {
            position: [0.0, 2.0, 0.0],
            target: [0.0, 2.0, 10.0],
            vfov_deg: 50.0,
            intrinsics: None,
            near_m: Some(0.05),
            gltf_camera: None,
        },
        160,
        120,
    )
    .unwrap();
    assert!(beyond_reach(&behind).is_empty());
}

#[test]
fn a_scene_without_a_shadows_table_gets_shadow_volumes_and_its_shadows() {
    let text = "[site]\nlatitude = 48.0\nlongitude = 11.0\n[time]\nutc = \"2024-06-21T10:00:00Z\"\n[camera]\nposition = [6.0, 4.0, 6.0]\ntarget = [0.0, 0.0, 0.0]\n[output]\nwidth = 64\nheight = 48\n[ground]\nsize_m = 40.0\n[[object]]\ngenerate = { shape = \"sphere\", triangles = 400 }\ntranslation = [0.0, 1.5, 0.0]\n";
    let no_files = |_: &std::path::Path,
                    _: &daylit::scene::gltf::NodeFilter|
     -> Result<daylit::scene::geometry::MeshData, daylit::scene::gltf::GltfError> {
        Err(daylit::scene::gltf::GltfError::File("none".into()))
    };
    let scene =
        daylit::scene::Scene::from_toml_with(std::path::Path::new("no-shadows-table.toml"), text, &no_files).unwrap();
    assert_eq!(scene.file.shadows.technique, ShadowTechnique::Volumes);
    let frame = daylit::cpu::CpuRenderer::new(&scene).render_with(
        &scene,
        &[daylit::scene::Aov::Visibility, daylit::scene::Aov::Normal],
        daylit::renderer::shadows::truth::SunSampling::Point,
        &mut daylit::profile::Profiler::default(),
    );
    // Ground pixels (normal up) in the sphere's shadow: visibility 0 where the sun faces them.
    let (v, n) = (&frame.aovs[&daylit::scene::Aov::Visibility], &frame.aovs[&daylit::scene::Aov::Normal]);
    let shadowed = (0..v.len()).filter(|&i| n[3 * i + 1] > 0.99 && v[i] < 0.5).count();
    assert!(shadowed > 10, "the sphere shades the ground ({shadowed} pixels)");
}
