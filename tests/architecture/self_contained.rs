//! The repository stands on its own: nothing a test, a benchmark default, an example, the build
//! script or a CI script reads may lie outside the checkout. A clone with nothing beside it
//! must build and pass; this scan catches a path that would break that before CI does.

use std::path::{Component, Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Source files of the folders that must not name a path outside the checkout.
fn sources() -> Vec<PathBuf> {
    let mut out = vec![root().join("build.rs")];
    let mut stack: Vec<PathBuf> =
        ["src", "tests", "examples", "ci", ".ci", "fuzz"].iter().map(|d| root().join(d)).collect();
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else { continue };
        for e in entries.flatten() {
            let p = e.path();
            // Copied reference data describes its own origin; it is data, not code that reads.
            // This file holds the patterns it looks for (its own test checks the detector).
            if p.starts_with(root().join("tests/data"))
                || p.ends_with("target")
                || p.ends_with("corpus")
                || p.ends_with(file!().rsplit('/').next().unwrap_or_default())
            {
                continue;
            }
            if p.is_dir() {
                stack.push(p);
            } else if matches!(
                p.extension().and_then(|x| x.to_str()),
                Some("rs" | "sh" | "toml" | "glsl" | "comp" | "vert" | "frag" | "py")
            ) || p.file_name().is_some_and(|n| n == "run")
            {
                out.push(p);
            }
        }
    }
    out
}

/// Resolves `rel` against `base` lexically (no symlinks) and says whether it stays in the repo.
fn stays_inside(base: &Path, rel: &str) -> bool {
    let mut parts: Vec<Component> = base.strip_prefix(root()).unwrap_or(base).components().collect();
    for c in Path::new(rel).components() {
        match c {
            Component::ParentDir => {
                if parts.pop().is_none() {
                    return false;
                }
            }
            Component::CurDir => {}
            other => parts.push(other),
        }
    }
    true
}

/// Folders that lie beside the checkout (its parent's other entries): a source naming one of
/// them as a path reads something a clone does not have. Read from the disk, so the scan
/// works wherever the checkout stands and names no folder itself.
fn folders_beside() -> Vec<String> {
    let own = root().file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let Some(parent) = root().parent().map(Path::to_path_buf) else { return Vec::new() };
    let Ok(entries) = std::fs::read_dir(parent) else { return Vec::new() };
    entries
        .flatten()
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| *n != own && n.len() > 2)
        .collect()
}

/// Whether `line` names `folder/` as a path segment (not as the end of a longer name).
fn names_folder(line: &str, folder: &str) -> bool {
    let needle = format!("{folder}/");
    line.match_indices(&needle)
        .any(|(i, _)| line[..i].chars().next_back().is_none_or(|c| !(c.is_ascii_alphanumeric() || "._-".contains(c))))
}

/// Every run of path characters in `text` that climbs with `../`.
fn relative_climbs(text: &str) -> Vec<String> {
    let is_path = |c: char| c.is_ascii_alphanumeric() || "._-/".contains(c);
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in text.char_indices().chain(std::iter::once((text.len(), ' '))) {
        match (is_path(c), start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                let run = &text[s..i];
                if let Some(k) = run.find("../") {
                    out.push(run[k..].to_string());
                }
                start = None;
            }
            _ => {}
        }
    }
    out
}

#[test]
fn no_source_names_a_path_outside_the_checkout() {
    let files = sources();
    assert!(files.len() > 40, "the scan found only {} files; is it looking in the right place?", files.len());
    let beside = folders_beside();
    let mut bad = Vec::new();
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap_or_default();
        let rel_file = file.strip_prefix(root()).unwrap().display().to_string();
        for (n, line) in text.lines().enumerate() {
            for forbidden in ["/work/", "/home/"] {
                if line.contains(forbidden) {
                    bad.push(format!("{rel_file}:{}: names '{forbidden}': {}", n + 1, line.trim()));
                }
            }
            for folder in beside.iter().filter(|f| names_folder(line, f)) {
                bad.push(format!(
                    "{rel_file}:{}: names '{folder}/', which lies beside the checkout: {}",
                    n + 1,
                    line.trim()
                ));
            }
            for climb in relative_climbs(line) {
                // `include_str!` resolves against the file's folder; paths at run time against
                // the repository root (tests and the CLI run there). Either may be meant.
                let from_file = stays_inside(file.parent().unwrap(), &climb);
                let from_root = stays_inside(&root(), &climb);
                if !from_file && !from_root {
                    bad.push(format!("{rel_file}:{}: '{climb}' leaves the checkout", n + 1));
                }
            }
        }
    }
    assert!(bad.is_empty(), "paths outside the repository:\n{}", bad.join("\n"));
}

#[test]
fn the_scan_catches_a_path_beside_the_checkout() {
    // The detector itself: a climb out of the repository is caught, one that stays is not.
    assert_eq!(relative_climbs(r#"let p = "../beside/data/sun.csv";"#), vec!["../beside/data/sun.csv"]);
    assert!(!stays_inside(&root(), "../beside/data/sun.csv"));
    assert!(names_folder(r#"Path::new("beside/data")"#, "beside"));
    assert!(!names_folder(r#"Path::new("alongside/data")"#, "beside"));
    assert!(stays_inside(&root().join("src/sky"), "../../assets/sky/hosek/x.csv"));
    assert!(!stays_inside(&root().join("src/sky"), "../../../x.csv"));
}

#[test]
fn reference_data_is_in_the_repository_unaltered() {
    // PROVENANCE.md lists each file's sha256 as copied; a changed byte fails here.
    let dir = root().join("tests/data/reference");
    let provenance = std::fs::read_to_string(dir.join("PROVENANCE.md")).unwrap();
    let mut checked = 0;
    for line in provenance.lines().filter(|l| l.starts_with("| ") && l.contains(".csv") || l.contains("README.md |")) {
        let cells: Vec<&str> = line.split('|').map(str::trim).filter(|c| !c.is_empty()).collect();
        let [file, sum] = cells[..] else { continue };
        let bytes = std::fs::read(dir.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(sha256_hex(&bytes), sum, "{file} differs from the copy recorded in PROVENANCE.md");
        checked += 1;
    }
    assert_eq!(checked, 5, "PROVENANCE.md should list five files");
}

fn sha256_hex(data: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(data).iter().map(|b| format!("{b:02x}")).collect()
}
