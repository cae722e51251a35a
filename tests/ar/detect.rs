//! `daylit ar detect` on real photographs (tests/data/apriltag, with their provenance): the
//! reference tags are found, with their corners in the library's order.

use std::path::{Path, PathBuf};

use daylit::ar::detect::{detect_file, DetectOptions};

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/apriltag")
}

/// The reference tags of one photo: id and four corners.
fn reference(photo: &Path) -> Vec<(usize, [[f64; 2]; 4])> {
    let text = std::fs::read_to_string(photo.with_extension("txt")).unwrap();
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let (id, rest) = l.split_once(',').unwrap();
            let v: Vec<f64> = rest
                .split(|c: char| c == '(' || c == ')' || c == ',' || c.is_whitespace())
                .filter(|s| !s.is_empty())
                .map(|s| s.parse().unwrap())
                .collect();
            assert_eq!(v.len(), 8, "{l}");
            (id.trim().parse().unwrap(), [[v[0], v[1]], [v[2], v[3]], [v[4], v[5]], [v[6], v[7]]])
        })
        .collect()
}

fn corner_rms(a: &[[f64; 2]; 4], b: &[[f64; 2]; 4]) -> f64 {
    let s: f64 = a.iter().zip(b).map(|(p, q)| (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sum();
    (s / 4.0).sqrt()
}

#[test]
fn nine_in_ten_reference_tags_are_found_within_a_pixel() {
    let mut photos: Vec<PathBuf> = std::fs::read_dir(data())
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "jpg"))
        .collect();
    photos.sort();
    assert_eq!(photos.len(), 3);
    let (mut total, mut found, mut worst) = (0, 0, 0.0f64);
    for photo in &photos {
        let tags = detect_file(photo, &DetectOptions::default()).unwrap();
        for (id, corners) in reference(photo) {
            total += 1;
            // The detection of that id whose corners (in the same order) lie nearest.
            let best = tags
                .iter()
                .filter(|t| t.id == id)
                .map(|t| corner_rms(&t.corners, &corners))
                .fold(f64::INFINITY, f64::min);
            if best < 1.0 {
                found += 1;
                worst = worst.max(best);
            }
        }
    }
    eprintln!("found {found} of {total} reference tags; worst corner RMS of those {worst:.3} px");
    assert!(found as f64 >= 0.9 * total as f64, "{found} of {total}");
}

fn daylit(args: &[&str]) -> (bool, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_daylit")).args(args).output().unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

#[test]
fn the_cli_prints_tags_as_json_with_a_pose_facing_the_camera() {
    let photo = data().join("34139872896_defdb2f8d9_c.jpg");
    let photo = photo.to_str().unwrap();
    let (ok, out, err) =
        daylit(&["ar", "detect", photo, "--json", "--intrinsics", "700,700,399.5,266.5", "--tag-size", "0.1"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.lines().next().unwrap()).unwrap();
    let tags = v["tags"].as_array().unwrap();
    assert!(tags.len() >= 9, "{}", tags.len());
    for t in tags {
        assert_eq!(t["family"], "tag36h11");
        assert_eq!(t["corners"].as_array().unwrap().len(), 4);
        let pose = &t["pose"];
        let z = pose["translation_m"][2].as_f64().unwrap();
        assert!(z > 0.0, "the tag is in front of the camera");
        assert!(pose["reprojection_rms_px"].as_f64().unwrap() < 1.0);
        // The tag's +z (rotation's third column) points back towards the camera.
        let r = pose["rotation_rows"].as_array().unwrap();
        let normal: Vec<f64> = (0..3).map(|i| r[i][2].as_f64().unwrap()).collect();
        let t: Vec<f64> = (0..3).map(|i| pose["translation_m"][i].as_f64().unwrap()).collect();
        assert!(normal.iter().zip(&t).map(|(n, t)| n * t).sum::<f64>() < 0.0);
    }
}

#[test]
fn bad_images_and_arguments_are_named() {
    let (ok, _, err) = daylit(&["ar", "detect", "no/such.png"]);
    assert!(!ok && err.contains("no/such.png"), "{err}");
    let readme = Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md");
    let (ok, _, err) = daylit(&["ar", "detect", readme.to_str().unwrap()]);
    assert!(!ok && err.contains("README.md") && err.contains("not an image"), "{err}");
    let photo = data().join("34139872896_defdb2f8d9_c.jpg");
    let (ok, _, err) = daylit(&["ar", "detect", photo.to_str().unwrap(), "--tag-size", "0.1"]);
    assert!(!ok && err.contains("--intrinsics and --tag-size go together"), "{err}");
    let (ok, _, err) = daylit(&["ar", "detect", photo.to_str().unwrap(), "--intrinsics", "1,2,3", "--tag-size", "0.1"]);
    assert!(!ok && err.contains("four numbers"), "{err}");
    let (ok, _, err) =
        daylit(&["ar", "detect", photo.to_str().unwrap(), "--intrinsics", "0,1,1,1", "--tag-size", "0.1"]);
    assert!(!ok && err.contains("must be positive"), "{err}");
    // A truncated JPEG is refused with the file's name, not a panic.
    let dir = std::env::temp_dir().join(format!("daylit-ar-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bytes = std::fs::read(&photo).unwrap();
    let cut = dir.join("cut.jpg");
    std::fs::write(&cut, &bytes[..bytes.len() / 3]).unwrap();
    let (ok, _, err) = daylit(&["ar", "detect", cut.to_str().unwrap()]);
    assert!(!err.contains("panicked"), "{err}");
    assert!(ok || err.contains("cut.jpg"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
