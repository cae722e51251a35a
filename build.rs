//! Compiles every GLSL shader that lives beside the Rust of its technique (`src/**/*.{vert,frag,
//! comp}`) to SPIR-V (Vulkan 1.3, SPIR-V 1.6) with glslang, and writes `shaders.rs` into
//! OUT_DIR: one `pub const` `Shader` (path, variant, SPIR-V words) per shader and variant, named
//! after its path under `src/renderer/` (`shadows/maps/blur.comp`, variant `fp16` ->
//! `SHADOWS_MAPS_BLUR_FP16_COMP`), and `ALL`, every one of them. A compile error fails the build and
//! names the file and line.
//!
//! `#include "x.glsl"` resolves relative to the including file first, then in
//! `src/renderer/glsl/`, the few headers every technique shares.
//!
//! Variants are declared in a table at the top of the shader, one line each:
//! `// variant NAME: DEFINE[=VALUE] ...`. Every shader is also built as it is (no defines).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use glslang::{
    include::{IncludeHandler, IncludeResult, IncludeType},
    Compiler, CompilerOptions, ShaderInput, ShaderSource, ShaderStage, SourceLanguage, SpirvVersion, Target,
    VulkanVersion,
};

const SHADER_ROOT: &str = "src/renderer";
const SHARED_HEADERS: &str = "src/renderer/glsl";

struct Includes {
    top_level: PathBuf,
    shared: PathBuf,
}

impl IncludeHandler for Includes {
    fn include(
        &mut self,
        _ty: IncludeType,
        header_name: &str,
        includer_name: &str,
        _include_depth: usize,
    ) -> Option<IncludeResult> {
        // Nested includes name their includer by the path returned below; the shader itself
        // comes in under glslang's own name for it.
        let includer = Path::new(includer_name);
        let includer = if includer.is_file() { includer } else { self.top_level.as_path() };
        let beside = includer.parent().unwrap_or(Path::new(".")).join(header_name);
        let path = if beside.is_file() { beside } else { self.shared.join(header_name) };
        let data = std::fs::read_to_string(&path).ok()?;
        Some(IncludeResult { name: normalise(&path).display().to_string(), data })
    }
}

/// The path with each parent step folded into the folder before it, so messages and includer
/// names stay short and stable.
fn normalise(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            std::path::Component::ParentDir if out.file_name().is_some() => {
                out.pop();
            }
            std::path::Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

fn stage_of(path: &Path) -> Option<ShaderStage> {
    match path.extension()?.to_str()? {
        "vert" => Some(ShaderStage::Vertex),
        "frag" => Some(ShaderStage::Fragment),
        "comp" => Some(ShaderStage::Compute),
        _ => None,
    }
}

/// glslang names the top-level source "0" in its log; put the real path there so the message
/// reads `src/renderer/foo/bar.comp:12: ...`.
fn readable_log(log: &str, path: &Path) -> String {
    log.replace("ERROR: 0:", &format!("ERROR: {}:", path.display()))
        .replace("WARNING: 0:", &format!("WARNING: {}:", path.display()))
}

/// One build of a shader: its variant's name ("" for the shader as it is) and its defines.
struct Variant {
    name: String,
    defines: Vec<(String, Option<String>)>,
}

/// The shader as it is, then each `// variant NAME: A=1 B` line of its table.
fn variants_of(path: &Path, text: &str) -> Result<Vec<Variant>, String> {
    let mut variants = vec![Variant { name: String::new(), defines: Vec::new() }];
    for (number, line) in text.lines().enumerate() {
        let Some(rest) = line.trim().strip_prefix("// variant ") else { continue };
        let at = |msg: &str| format!("{}:{}: {msg}", path.display(), number + 1);
        let (name, defines) =
            rest.split_once(':').ok_or_else(|| at("expected `// variant NAME: DEFINE[=VALUE] ...`"))?;
        let name = name.trim();
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(at(&format!("variant name `{name}` must be letters, digits and _")));
        }
        if variants.iter().any(|v| v.name == name) {
            return Err(at(&format!("variant `{name}` declared twice")));
        }
        let defines: Vec<_> = defines
            .split_whitespace()
            .map(|d| match d.split_once('=') {
                Some((k, v)) => (k.to_string(), Some(v.to_string())),
                None => (d.to_string(), None),
            })
            .collect();
        if defines.is_empty() {
            return Err(at(&format!("variant `{name}` defines nothing")));
        }
        variants.push(Variant { name: name.to_string(), defines });
    }
    Ok(variants)
}

fn compile(compiler: &Compiler, path: &Path, text: &str, variant: &Variant, shared: &Path) -> Result<Vec<u32>, String> {
    let stage = stage_of(path).expect("filtered by extension");
    let source = ShaderSource::from(text.to_string());
    let options = CompilerOptions {
        source_language: SourceLanguage::GLSL,
        // SPIR-V 1.5, the newest Vulkan 1.2 accepts: daylit also runs on 1.2 devices with the
        // dynamic rendering and synchronization2 extensions (RenderDoc's layer on lavapipe is one).
        target: Target::Vulkan { version: VulkanVersion::Vulkan1_2, spirv_version: SpirvVersion::SPIRV1_5 },
        version_profile: None,
        ..Default::default()
    };
    let defines: Vec<(&str, Option<&str>)> = variant.defines.iter().map(|(k, v)| (k.as_str(), v.as_deref())).collect();
    let mut includes = Includes { top_level: path.to_path_buf(), shared: shared.to_path_buf() };
    let defines = (!defines.is_empty()).then_some(defines.as_slice());
    let input = ShaderInput::new(&source, stage, &options, defines, Some(&mut includes))
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let shader = compiler.create_shader(input).map_err(|e| readable_log(&e.to_string(), path))?;
    let mut program = compiler.create_program();
    program.add_shader(&shader);
    program.compile(stage).map_err(|e| readable_log(&e.to_string(), path))
}

/// The path a shader's constant is named after: the variant joins the stem, and a stem that
/// repeats its folder's name is left out (`gbuffer/gbuffer.frag`, `surface` ->
/// `gbuffer_surface.frag`, so `GBUFFER_SURFACE_FRAG`).
fn constant_path(name: &str, variant: &str) -> String {
    let (stem, ext) = name.rsplit_once('.').unwrap();
    let (folder, file) = stem.rsplit_once('/').unwrap_or(("", stem));
    let repeats = folder.rsplit('/').next() == Some(file);
    let mut full = if repeats { folder.to_string() } else { stem.to_string() };
    if !variant.is_empty() {
        full = format!("{full}_{variant}");
    }
    format!("{full}.{ext}")
}

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let shader_root = root.join(SHADER_ROOT);
    println!("cargo:rerun-if-changed=src");
    let mut entries = Vec::new();
    let mut headers = Vec::new();
    let mut dirs = vec![root.join("src")];
    while let Some(dir) = dirs.pop() {
        println!("cargo:rerun-if-changed={}", dir.display());
        for e in std::fs::read_dir(&dir).expect("src/ exists").flatten() {
            let p = e.path();
            if p.is_dir() {
                dirs.push(p);
            } else if stage_of(&p).is_some() {
                entries.push(p);
            } else if p.extension().is_some_and(|e| e == "glsl") {
                headers.push(p);
            }
        }
    }
    entries.sort();
    for h in &headers {
        println!("cargo:rerun-if-changed={}", h.display());
    }

    let compiler = Compiler::acquire().expect("glslang compiler");
    let mut generated = String::from("// Generated by build.rs from the shaders under src/. Do not edit.\n");
    let mut all = String::from("/// Every shader and variant.\n");
    all.push_str("pub const ALL: &[Shader] = &[\n");
    let mut failures = Vec::new();
    for path in &entries {
        println!("cargo:rerun-if-changed={}", path.display());
        // Cargo runs build scripts in the manifest directory, so the relative path both opens
        // the file and keeps error messages short.
        let rel = path.strip_prefix(&root).unwrap_or(path);
        let Ok(name) = path.strip_prefix(&shader_root) else {
            failures.push(format!("{}: shaders live under {SHADER_ROOT}/", rel.display()));
            continue;
        };
        let name = name.to_str().unwrap().replace('\\', "/");
        let text = match std::fs::read_to_string(rel) {
            Ok(t) => t,
            Err(e) => {
                failures.push(format!("{}: {e}", rel.display()));
                continue;
            }
        };
        let variants = match variants_of(rel, &text) {
            Ok(v) => v,
            Err(e) => {
                failures.push(e);
                continue;
            }
        };
        for variant in &variants {
            match compile(compiler, rel, &text, variant, Path::new(SHARED_HEADERS)) {
                Ok(words) => {
                    let full = constant_path(&name, &variant.name);
                    let ident = full.replace(['.', '-', '/'], "_").to_uppercase();
                    let what = if variant.name.is_empty() {
                        format!("`{SHADER_ROOT}/{name}`")
                    } else {
                        format!("`{SHADER_ROOT}/{name}`, variant `{}`", variant.name)
                    };
                    writeln!(
                        generated,
                        "/// {what}.\npub const {ident}: Shader = Shader {{ path: {name:?}, variant: {:?}, spirv: &{words:?} }};",
                        variant.name
                    )
                    .unwrap();
                    writeln!(all, "    {ident},").unwrap();
                }
                Err(msg) => failures.push(msg),
            }
        }
    }
    if !failures.is_empty() {
        for f in &failures {
            eprintln!("{f}");
        }
        panic!("shader compilation failed:\n{}", failures.join("\n"));
    }
    all.push_str("];\n");
    generated.push_str(&all);
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap()).join("shaders.rs");
    std::fs::write(out, generated).unwrap();
}
