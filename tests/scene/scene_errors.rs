//! Bad scenes get one clear error naming the file, the line or key, and what was wrong.

use std::path::Path;

use daylit::scene::Scene;

const GOOD: &str = r#"
[site]
latitude = 1.56
longitude = 103.64

[time]
local = "2011-05-14T10:16:00"
tz = "Asia/Kuala_Lumpur"

[ground]
size_m = 50.0

[camera]
position = [10.0, 5.0, 10.0]
target = [0.0, 0.0, 0.0]
"#;

fn load(text: &str) -> Result<Scene, String> {
    Scene::from_toml(Path::new("scenes/test.toml"), text).map_err(|e| e.to_string())
}

fn error_of(text: &str) -> String {
    load(text).expect_err("the scene should be rejected")
}

#[test]
fn the_good_scene_loads() {
    let s = load(GOOD).unwrap();
    assert!(s.lighting.sun_above_horizon());
    assert_eq!(s.geometry.triangle_count(), 2);
}

#[test]
fn latitude_out_of_range_names_file_line_and_value() {
    let e = error_of(&GOOD.replace("latitude = 1.56", "latitude = 91"));
    assert!(e.starts_with("scenes/test.toml"), "{e}");
    assert!(e.contains("line 3"), "{e}");
    assert!(e.contains("latitude 91 is outside -90..90"), "{e}");
}

#[test]
fn unknown_time_zone_is_named() {
    let e = error_of(&GOOD.replace("Asia/Kuala_Lumpur", "Mars/Olympus_Mons"));
    assert!(e.contains("time.tz") && e.contains("Mars/Olympus_Mons"), "{e}");
}

#[test]
fn skipped_local_time_is_rejected() {
    // Clocks in Paris jumped from 02:00 to 03:00 on 2021-03-28.
    let e = error_of(
        &GOOD.replace("2011-05-14T10:16:00", "2021-03-28T02:30:00").replace("Asia/Kuala_Lumpur", "Europe/Paris"),
    );
    assert!(e.contains("does not exist"), "{e}");
}

#[test]
fn malformed_date_is_named() {
    let e = error_of(&GOOD.replace("2011-05-14T10:16:00", "2011-13-45T10:16:00"));
    assert!(e.contains("time.local") && e.contains("2011-13-45"), "{e}");
}

#[test]
fn unknown_key_is_named_with_its_line() {
    let e = error_of(&GOOD.replace("size_m = 50.0", "size_m = 50.0\ncolour = 3"));
    assert!(e.contains("unknown field `colour`"), "{e}");
    assert!(e.contains("line 12"), "{e}");
}

#[test]
fn missing_gltf_file_names_the_object_and_path() {
    let e = error_of(&format!("{GOOD}\n[[object]]\ngltf = \"nowhere.gltf\"\n"));
    assert!(e.contains("object 1") && e.contains("nowhere.gltf"), "{e}");
}

#[test]
fn unknown_aov_is_named() {
    let e = error_of(&format!("{GOOD}\n[output]\naovs = [\"depth\", \"motion\"]\n"));
    assert!(e.contains("unknown AOV 'motion'"), "{e}");
}

#[test]
fn camera_looking_at_itself_is_rejected() {
    let e = error_of(&GOOD.replace("target = [0.0, 0.0, 0.0]", "target = [10.0, 5.0, 10.0]"));
    assert!(e.contains("camera"), "{e}");
}

#[test]
fn negative_albedo_is_rejected() {
    let e = error_of(&GOOD.replace("size_m = 50.0", "size_m = 50.0\nalbedo = [-0.1, 0.2, 0.2]"));
    assert!(e.contains("albedo"), "{e}");
}

#[test]
fn malformed_gltf_is_an_error_not_a_panic() {
    let dir = std::env::temp_dir().join(format!("daylit-bad-gltf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("broken.gltf"), "{ \"asset\": { \"version\": \"2.0\" }, \"meshes\": [ {").unwrap();
    let scene = dir.join("scene.toml");
    let text = format!("{GOOD}\n[[object]]\ngltf = \"broken.gltf\"\n");
    let e = Scene::from_toml(&scene, &text).map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("broken.gltf") && e.contains("invalid glTF JSON") && e.contains("line 1 column 46"), "{e}");
}

#[test]
fn non_finite_numbers_are_named_with_their_key() {
    // TOML has nan and inf literals; every number that reaches a transform, the camera or the
    // sun must be finite.
    let cases = [
        ("size_m = 50.0", "size_m = inf", "expected a positive finite number"),
        ("target = [0.0, 0.0, 0.0]", "target = [0.0, nan, 0.0]", "must be finite"),
        ("latitude = 1.56", "latitude = nan", "latitude NaN is outside"),
    ];
    for (from, to, want) in cases {
        let e = error_of(&GOOD.replace(from, to));
        assert!(e.starts_with("scenes/test.toml") && e.contains(want), "{to}: {e}");
    }
    let e = error_of(&format!("{GOOD}\n[[object]]\ngltf = \"x.gltf\"\nyaw_deg = nan\n"));
    assert!(e.contains("yaw_deg") && e.contains("expected a finite number, got NaN"), "{e}");
    let e = error_of(&GOOD.replace(
        "target = [0.0, 0.0, 0.0]",
        "target = [0.0, 0.0, 0.0]\nintrinsics = { fx = 500.0, fy = 500.0, cx = nan, cy = 240.0 }",
    ));
    assert!(e.contains("cx = nan") && e.contains("principal point (px) NaN"), "{e}");
}

#[test]
fn numbers_that_overflow_f32_are_refused() {
    // Found by fuzzing: a finite f64 principal point that becomes inf in the f32 projection.
    let e = error_of(&GOOD.replace(
        "target = [0.0, 0.0, 0.0]",
        "target = [0.0, 0.0, 0.0]\nintrinsics = { fx = 500.0, fy = 500.0, cx = 320.0, cy = 2.4e109 }",
    ));
    assert!(e.contains("cy = 2.4e109") && e.contains("principal point (px)") && e.contains("is outside"), "{e}");
    let e = error_of(&GOOD.replace("position = [10.0, 5.0, 10.0]", "position = [1e300, 5.0, 10.0]"));
    assert!(e.contains("beyond 1e6 m of the origin"), "{e}");
}

#[test]
fn sun_and_camera_values_outside_their_ranges_are_named() {
    let sun = |line: &str| error_of(&format!("{GOOD}\n[sun]\n{line}\n"));
    assert!(sun("pressure_hpa = -5.0").contains("pressure (hPa) -5 is outside 0..2000"));
    assert!(sun("temperature_c = 500.0").contains("temperature (C) 500 is outside"));
    assert!(sun("delta_t_s = 1e9").contains("delta T (s)"));
    assert!(sun("fixed_elevation_deg = 95.0\nfixed_azimuth_deg = 0.0").contains("sun elevation (deg) 95"));
    assert!(sun("fixed_elevation_deg = 45.0").contains("go together"));
    let e = error_of(&GOOD.replace("target = [0.0, 0.0, 0.0]", "target = [0.0, 0.0, 0.0]\nnear_m = 0.0"));
    assert!(e.contains("near plane (m) 0 is outside"), "{e}");
}

#[test]
fn a_ground_beyond_the_coordinate_limit_is_refused() {
    let e = error_of(&GOOD.replace("size_m = 50.0", "size_m = 1e9"));
    assert!(e.contains("object 'ground'") && e.contains("of the origin"), "{e}");
}

#[test]
fn malformed_toml_names_the_line() {
    let e = error_of(&GOOD.replace("[camera]", "[camera"));
    assert!(e.starts_with("scenes/test.toml") && e.contains("line 13"), "{e}");
    let e = error_of("");
    assert!(e.contains("missing field `site`"), "{e}");
    let e = error_of(&GOOD.replace("latitude = 1.56", "latitude = \"north\""));
    assert!(e.contains("line 3") && e.contains("expected f64"), "{e}");
}

#[test]
fn shadow_keys_are_read_and_checked() {
    let s = load(&format!(
        "{GOOD}\n[sun]\ndirection = [1.0, 1.0, 0.0]\nangular_diameter_deg = 0.6\n[shadows]\ntechnique = \"volumes\"\nsilhouette = \"per-triangle\"\nvolume_clamp = false\n[[object]]\ngenerate = {{ shape = \"sphere\", triangles = 2000 }}\nrotation_deg = [10.0, 20.0, 30.0]\n"
    ))
    .unwrap();
    let d = s.lighting.sun_direction.0;
    assert!((d - glam::Vec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-7 && d.z == 0.0);
    assert!((s.lighting.sun.apparent_elevation_deg() - 45.0).abs() < 1e-9);
    assert_eq!(s.lighting.sun_angular_diameter_deg, 0.6);
    assert_eq!(s.file.shadows.technique, daylit::scene::ShadowTechnique::Volumes);
    assert!(s.geometry.triangle_count() > 1900);
    // Without the key the disc is the date's apparent diameter (mid-May: about 0.528 deg).
    let d = load(GOOD).unwrap().lighting.sun_angular_diameter_deg;
    assert!((d - 0.528).abs() < 0.002, "{d}");

    let e = error_of(&format!("{GOOD}\n[sun]\ndirection = [0.0, 0.0, 0.0]\n"));
    assert!(e.contains("direction") && e.contains("has no length"), "{e}");
    let e = error_of(&format!("{GOOD}\n[sun]\ndirection = [0.0, nan, 1.0]\n"));
    assert!(e.contains("must be finite"), "{e}");
    let e =
        error_of(&format!("{GOOD}\n[[object]]\ngltf = \"a.gltf\"\nyaw_deg = 10.0\nrotation_deg = [0.0, 10.0, 0.0]\n"));
    assert!(e.contains("object 1") && e.contains("yaw_deg or rotation_deg, not both"), "{e}");
    let e = error_of(&format!("{GOOD}\n[[object]]\nname = \"x\"\n"));
    assert!(e.contains("needs gltf"), "{e}");
    let e = error_of(&format!("{GOOD}\n[[object]]\ngenerate = {{ shape = \"sphere\", triangles = 5 }}\n"));
    assert!(e.contains("generate.triangles 5 is outside"), "{e}");
    let e = error_of(&format!("{GOOD}\n[[object]]\ngenerate = {{ shape = \"cone\", triangles = 500 }}\n"));
    assert!(e.contains("cone") && e.contains("sphere"), "{e}");
}

#[test]
fn rotation_is_rz_ry_rx_about_fixed_axes_x_first() {
    // X first, then Z: right-handed, 90 deg about X takes +Y to +Z, which Z then keeps.
    let m = daylit::scene::object_transform([0.0; 3], [90.0, 0.0, 90.0], [1.0; 3]);
    let y = m.transform_vector3(glam::Vec3::Y);
    assert!((y - glam::Vec3::Z).length() < 1e-6, "{y}");
    // +X: unchanged by X, then to +Y by Z.
    let x = m.transform_vector3(glam::Vec3::X);
    assert!((x - glam::Vec3::Y).length() < 1e-6, "{x}");
    // yaw_deg = [0, yaw, 0]: counter-clockwise seen from above takes +X towards -Z.
    let yaw = daylit::scene::object_transform([0.0; 3], [0.0, 90.0, 0.0], [1.0; 3]).transform_vector3(glam::Vec3::X);
    assert!((yaw - glam::Vec3::NEG_Z).length() < 1e-6, "{yaw}");
}

#[test]
fn bad_sky_light_and_sky_lut_settings_are_named() {
    let e = error_of(&format!("{GOOD}\n[sky_light]\nmode = \"radiosity-culled\"\ntolerance = -0.5\n"));
    assert!(e.starts_with("scenes/test.toml") && e.contains("sky_light.tolerance -0.5 is outside 0..1"), "{e}");
    let e = error_of(&format!("{GOOD}\n[sky_light]\nmask = \"frustum\"\n"));
    assert!(e.contains("frustum") && e.contains("cafrag"), "{e}");
    let e = error_of(&format!("{GOOD}\n[sky_light]\niterations_per_frame = 0\n"));
    assert!(e.contains("sky_light.iterations_per_frame 0 is outside 1..256"), "{e}");
    let e = error_of(&format!("{GOOD}\n[sky]\nlut_size = [1, 64]\n"));
    assert!(e.contains("sky.lut_size [1, 64]"), "{e}");
    let e = error_of(&format!("{GOOD}\n[sky]\nlut = \"maybe\"\n"));
    assert!(e.contains("maybe"), "{e}");
    assert!(load(&format!("{GOOD}\n[sky]\nlut = \"off\"\nlut_size = [64, 32]\n")).is_ok());
}

#[test]
fn the_ar_table_is_read_and_checked() {
    let ar = "\n[ar]\nmarker = { id = 4, columns = 2, rows = 2, size_m = 0.12, heading_deg = 30.0 }\ncamera = { fx = 700.0, fy = 700.0, cx = 320.0, cy = 240.0 }\nexposure = \"locked\"\n";
    let s = load(&format!("{GOOD}{ar}")).unwrap();
    let a = s.file.ar.as_ref().unwrap();
    assert_eq!((a.marker.id, a.marker.columns, a.marker.rows), (4, 2, 2));
    assert!((a.marker.pitch() - 0.18).abs() < 1e-12);
    assert_eq!(a.camera.intrinsics().unwrap().fx, 700.0);
    let bad = |table: &str| error_of(&format!("{GOOD}\n[ar]\n{table}"));
    let camera = "camera = { fx = 700.0, fy = 700.0, cx = 320.0, cy = 240.0 }\n";
    let e = bad(&format!("marker = {{ family = \"tag25h9\", size_m = 0.1 }}\n{camera}"));
    assert!(e.starts_with("scenes/test.toml") && e.contains("only tag36h11"), "{e}");
    let e = bad(&format!("marker = {{ id = 600, size_m = 0.1 }}\n{camera}"));
    assert!(e.contains("ar.marker.id 600"), "{e}");
    let e = bad(&format!("marker = {{ id = 580, columns = 3, rows = 3, size_m = 0.1 }}\n{camera}"));
    assert!(e.contains("runs past tag36h11's last id"), "{e}");
    let e = bad(&format!("marker = {{ size_m = 0.0 }}\n{camera}"));
    assert!(e.contains("ar.marker.size_m 0"), "{e}");
    let e = bad(&format!("marker = {{ size_m = 0.1, pitch_m = 0.1 }}\n{camera}"));
    assert!(e.contains("pitch_m 0.1 must be at least"), "{e}");
    let e = bad(&format!("marker = {{ size_m = 0.1, heading_deg = nan }}\n{camera}"));
    assert!(e.contains("heading_deg"), "{e}");
    let e = bad("marker = { size_m = 0.1 }\ncamera = { fx = -1.0, fy = 700.0, cx = 320.0, cy = 240.0 }\n");
    assert!(e.contains("ar.camera") && e.contains("must be positive"), "{e}");
    let e = bad(&format!("marker = {{ size_m = 0.1 }}\n{camera}sky = \"photo\"\n"));
    assert!(e.contains("photo"), "{e}");
    let e = bad("marker = { size_m = 0.1 }\n");
    assert!(e.contains("camera"), "a missing camera is named: {e}");
}
