//! Replays the committed fuzz corpus (`fuzz/corpus/<target>/`) through the same entry points the
//! fuzz targets call, on stable Rust: every input must come back as Ok or Err, never a panic.
//! Inputs that once crashed a target are kept there (named `crash-*`), so CI guards each fix
//! without a nightly toolchain or cargo-fuzz.

use std::path::PathBuf;

fn corpus(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus").join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files.into_iter().map(|p| (p.clone(), std::fs::read(&p).unwrap())).collect()
}

/// Runs every input of `target`, reporting the file of any that panics; returns how many loaded.
fn replay(target: &str, run: fn(&[u8]) -> Result<(), String>) -> usize {
    let inputs = corpus(target);
    assert!(!inputs.is_empty(), "no corpus for {target}");
    let mut ok = 0;
    let mut panicked = Vec::new();
    for (path, bytes) in &inputs {
        match std::panic::catch_unwind(|| run(bytes)) {
            Ok(Ok(())) => ok += 1,
            Ok(Err(_)) => {}
            Err(_) => panicked.push(path.display().to_string()),
        }
    }
    assert!(panicked.is_empty(), "{target}: {} input(s) panicked:\n{}", panicked.len(), panicked.join("\n"));
    eprintln!("{target}: {} inputs replayed, {ok} accepted", inputs.len());
    ok
}

#[test]
fn scene_corpus_never_panics_and_the_seed_scenes_load() {
    // The seeds are real scene files; at least those must load.
    assert!(replay("scene", daylit::fuzzing::scene_toml) >= 3);
}

#[test]
fn gltf_corpus_never_panics_and_the_seed_meshes_load() {
    assert!(replay("gltf", daylit::fuzzing::gltf) >= 5);
}

#[test]
fn batch_csv_corpus_never_panics_and_the_seed_batches_run() {
    assert!(replay("batch_csv", daylit::fuzzing::batch_csv) >= 7);
}
