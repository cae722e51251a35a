//! Holds the source tree to its layering, by reading it:
//! - no import cycle between top-level modules (`crate::scene` and `crate::renderer` may not
//!   import each other, whatever the files);
//! - no import cycle between modules at all, where a module using what an ancestor defines is
//!   not counted (the ancestor declares it; that is how Rust modules nest);
//! - device-free modules (the sun, the sky models, the scene, the camera, the CPU twins' math,
//!   the CPU renderer) reach no Vulkan code through any chain of imports;
//! - below the command line, no function returns `Result<_, String>`: errors are typed;
//! - no source file is over 600 lines, and no shader is a stub that only includes another file.
//!
//! Test modules (`#[cfg(test)] mod ... { }`) are left out: a test may use anything.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Modules whose whole subtree must stay device-free.
const DEVICE_FREE: &[&str] =
    &["sun", "sky", "scene", "camera", "shading", "raycast", "cpu", "metrics", "ar", "overlay"];
/// Any module path with one of these segments is device-free too (a technique's CPU twin and the
/// host math it shares with the GPU passes), as is the shadow truth.
const DEVICE_FREE_SEGMENTS: &[&str] = &["twin"];
const DEVICE_FREE_MODULES: &[&str] = &["renderer::shadows::truth", "renderer::frame::images", "renderer::ar::view"];
/// What a module that touches Vulkan names.
const VULKAN: &[&str] = &["ash::", "gpu_allocator", "crate::gpu"];

struct Module {
    path: String,
    file: PathBuf,
    /// The file's text without comments and test modules.
    code: String,
    children: BTreeSet<String>,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

fn module_path(src: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> = rel.components().map(|c| c.as_os_str().to_string_lossy().into_owned()).collect();
    if matches!(parts.last().map(String::as_str), Some("mod" | "lib" | "main")) {
        parts.pop();
    }
    parts.join("::")
}

/// The text with comments, string literals and `#[cfg(test)]` modules blanked out.
fn code_of(text: &str) -> String {
    let bytes = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < bytes.len() {
        if text[i..].starts_with("//") {
            while i < bytes.len() && bytes[i] != b'\n' {
                i += 1;
            }
        } else if text[i..].starts_with("/*") {
            i += text[i..].find("*/").map_or(bytes.len() - i, |k| k + 2);
        } else if bytes[i] == b'"' && !text[..i].ends_with('\'') {
            i += 1;
            while i < bytes.len() && bytes[i] != b'"' {
                i += if bytes[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if text[i..].starts_with("#[cfg(test)]") {
            // Skip the attribute and the item after it, up to its matching brace (or `;`).
            let mut depth = 0usize;
            let mut j = i + "#[cfg(test)]".len();
            while j < bytes.len() {
                match bytes[j] {
                    b'{' => depth += 1,
                    b'}' => {
                        depth -= 1;
                        if depth == 0 {
                            j += 1;
                            break;
                        }
                    }
                    b';' if depth == 0 => {
                        j += 1;
                        break;
                    }
                    _ => {}
                }
                j += 1;
            }
            i = j;
        } else {
            let c = text[i..].chars().next().unwrap();
            out.push(c);
            i += c.len_utf8();
        }
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// Every path the code names starting at `crate::`, with `use` groups expanded:
/// `crate::a::{b::c, d}` gives `a::b::c` and `a::d`.
fn crate_paths(code: &str, prefix: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(k) = code[from..].find(prefix) {
        let start = from + k;
        from = start + prefix.len();
        if start > 0 && code[..start].chars().next_back().is_some_and(is_ident) {
            continue;
        }
        expand(&code[from..], String::new(), &mut out);
    }
    out
}

/// Reads `a::b::{c, d::e}` from the start of `s` onto `base`.
fn expand(s: &str, base: String, out: &mut Vec<String>) -> usize {
    let mut path = base;
    let mut i = 0;
    let b = s.as_bytes();
    loop {
        let start = i;
        while i < b.len() && is_ident(b[i] as char) {
            i += 1;
        }
        if i > start {
            if !path.is_empty() {
                path.push_str("::");
            }
            path.push_str(&s[start..i]);
        }
        if s[i..].starts_with("::{") {
            i += 3;
            loop {
                while i < b.len() && (b[i] as char).is_whitespace() {
                    i += 1;
                }
                if i >= b.len() || b[i] == b'}' {
                    break;
                }
                i += expand(&s[i..], path.clone(), out);
                while i < b.len() && (b[i] as char).is_whitespace() {
                    i += 1;
                }
                if i < b.len() && b[i] == b',' {
                    i += 1;
                }
            }
            return i + 1;
        }
        if s[i..].starts_with("::") && s[i + 2..].starts_with(|c: char| is_ident(c)) {
            i += 2;
            continue;
        }
        // `self` in a group names the group's own path.
        let path = path.strip_suffix("::self").map(str::to_string).unwrap_or(path);
        out.push(path);
        // Skip an `as alias`.
        let rest = &s[i..];
        let trimmed = rest.trim_start();
        if let Some(alias) = trimmed.strip_prefix("as ") {
            let alias = alias.trim_start();
            let len = alias.find(|c: char| !is_ident(c)).unwrap_or(alias.len());
            return i + (rest.len() - alias.len()) + len;
        }
        return i;
    }
}

fn load() -> BTreeMap<String, Module> {
    let src = root().join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut modules = BTreeMap::new();
    for file in files {
        let path = module_path(&src, &file);
        if path == "main" {
            continue;
        }
        let text = std::fs::read_to_string(&file).unwrap();
        modules.insert(path.clone(), Module { path, file, code: code_of(&text), children: BTreeSet::new() });
    }
    let paths: Vec<String> = modules.keys().cloned().collect();
    for p in &paths {
        if let Some((parent, child)) = p.rsplit_once("::") {
            if let Some(m) = modules.get_mut(parent) {
                m.children.insert(child.to_string());
            }
        } else if !p.is_empty() {
            modules.get_mut("").unwrap().children.insert(p.clone());
        }
    }
    modules
}

/// The deepest module a path names.
fn resolve<'a>(modules: &'a BTreeMap<String, Module>, path: &str) -> Option<&'a str> {
    let segs: Vec<&str> = path.split("::").collect();
    (1..=segs.len())
        .rev()
        .map(|k| segs[..k].join("::"))
        .find_map(|c| modules.get_key_value(&c).map(|(k, _)| k.as_str()))
}

/// Each module's imports: `crate::` paths, `super::` paths and paths through its own children.
fn imports(modules: &BTreeMap<String, Module>) -> BTreeMap<String, BTreeSet<String>> {
    let mut edges = BTreeMap::new();
    for m in modules.values() {
        let mut to = BTreeSet::new();
        let mut named: Vec<String> = crate_paths(&m.code, "crate::");
        let parent = m.path.rsplit_once("::").map_or("", |(p, _)| p);
        for p in crate_paths(&m.code, "super::") {
            named.push(if parent.is_empty() { p } else { format!("{parent}::{p}") });
        }
        for p in crate_paths(&m.code, "self::") {
            named.push(format!("{}::{p}", m.path));
        }
        for line in m.code.lines() {
            let line = line.trim_start();
            let rest = line.strip_prefix("pub use ").or_else(|| line.strip_prefix("use "));
            if let Some(rest) = rest {
                let first = rest.split(|c: char| !is_ident(c)).next().unwrap_or("");
                if m.children.contains(first) {
                    let mut local = Vec::new();
                    expand(rest, String::new(), &mut local);
                    named.extend(
                        local.into_iter().map(|p| if m.path.is_empty() { p } else { format!("{}::{p}", m.path) }),
                    );
                }
            }
        }
        for p in named {
            if let Some(target) = resolve(modules, &p) {
                if target != m.path && !target.is_empty() {
                    to.insert(target.to_string());
                }
            }
        }
        edges.insert(m.path.clone(), to);
    }
    edges
}

/// A cycle in the graph, if any, as the list of nodes around it.
fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    #[derive(Clone, Copy, PartialEq)]
    enum Mark {
        New,
        Open,
        Done,
    }
    fn visit(
        n: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        marks: &mut BTreeMap<String, Mark>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        marks.insert(n.to_string(), Mark::Open);
        stack.push(n.to_string());
        for m in graph.get(n).into_iter().flatten() {
            match marks.get(m).copied().unwrap_or(Mark::New) {
                Mark::Open => {
                    let at = stack.iter().position(|s| s == m).unwrap();
                    let mut cycle = stack[at..].to_vec();
                    cycle.push(m.clone());
                    return Some(cycle);
                }
                Mark::New => {
                    if let Some(c) = visit(m, graph, marks, stack) {
                        return Some(c);
                    }
                }
                Mark::Done => {}
            }
        }
        stack.pop();
        marks.insert(n.to_string(), Mark::Done);
        None
    }
    let mut marks = BTreeMap::new();
    for n in graph.keys() {
        if marks.get(n).copied().unwrap_or(Mark::New) == Mark::New {
            if let Some(c) = visit(n, graph, &mut marks, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

fn top(path: &str) -> &str {
    path.split("::").next().unwrap()
}

fn is_ancestor(ancestor: &str, of: &str) -> bool {
    of.starts_with(&format!("{ancestor}::"))
}

#[test]
fn the_reader_sees_imports() {
    // The parser itself: groups, nested groups, `self`, aliases.
    let code = "use crate::a::{b::c, d::{e, f as g}, self};\nlet x = crate::h::i(1);";
    let mut got = crate_paths(code, "crate::");
    got.sort();
    assert_eq!(got, ["a", "a::b::c", "a::d::e", "a::d::f", "h::i"]);
    // Comments, strings and test modules are not code.
    let code = code_of("// crate::x\nlet s = \"crate::y\";\n#[cfg(test)]\nmod tests { use crate::z; }\nuse crate::w;");
    assert_eq!(crate_paths(&code, "crate::"), ["w"]);
    // And a real import is found: the renderer does import the scene.
    let modules = load();
    let edges = imports(&modules);
    assert!(edges["renderer"].contains("scene"), "{:?}", edges["renderer"]);
}

#[test]
fn the_cycle_finder_finds_cycles() {
    let graph = |edges: &[(&str, &str)]| {
        let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (a, b) in edges {
            g.entry(a.to_string()).or_default().insert(b.to_string());
        }
        g
    };
    assert_eq!(find_cycle(&graph(&[("a", "b"), ("b", "c"), ("c", "a")])).unwrap(), ["a", "b", "c", "a"]);
    assert!(find_cycle(&graph(&[("a", "b"), ("b", "c"), ("a", "c")])).is_none());
    // A module using its ancestor is how Rust nests; a sibling pair is a cycle.
    assert!(is_ancestor("renderer", "renderer::sky_light") && !is_ancestor("renderer::sky", "renderer::sky_light"));
}

#[test]
fn no_cycle_between_top_level_modules() {
    let modules = load();
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (from, to) in imports(&modules) {
        for t in to {
            if top(&from) != top(&t) && !from.is_empty() {
                graph.entry(top(&from).to_string()).or_default().insert(top(&t).to_string());
            }
        }
    }
    let nodes: BTreeSet<&String> = graph.keys().chain(graph.values().flatten()).collect();
    assert!(nodes.len() > 15, "too few modules read: {graph:?}");
    if let Some(cycle) = find_cycle(&graph) {
        panic!("top-level modules import each other in a circle: {}", cycle.join(" -> "));
    }
}

#[test]
fn no_cycle_between_modules() {
    let modules = load();
    let graph: BTreeMap<String, BTreeSet<String>> = imports(&modules)
        .into_iter()
        .map(|(from, to)| {
            let to = to.into_iter().filter(|t| !is_ancestor(t, &from)).collect();
            (from, to)
        })
        .collect();
    if let Some(cycle) = find_cycle(&graph) {
        let files: Vec<String> =
            cycle.iter().map(|m| modules[m].file.strip_prefix(root()).unwrap().display().to_string()).collect();
        panic!("modules import each other in a circle: {}", files.join(" -> "));
    }
}

fn device_free(path: &str) -> bool {
    DEVICE_FREE.iter().any(|d| path == *d || is_ancestor(d, path))
        || path.split("::").any(|s| DEVICE_FREE_SEGMENTS.contains(&s))
        || DEVICE_FREE_MODULES.iter().any(|d| path == *d || is_ancestor(d, path))
}

#[test]
fn device_free_modules_reach_no_vulkan_code() {
    let modules = load();
    let edges = imports(&modules);
    // A name, not a part of one (`Hash::` is no `ash::`).
    let names = |code: &str, what: &str| {
        code.match_indices(what).any(|(k, _)| !code[..k].chars().next_back().is_some_and(is_ident))
    };
    let touches_vulkan = |m: &Module| VULKAN.iter().find(|v| names(&m.code, v)).copied();
    let mut checked = 0;
    for m in modules.values().filter(|m| device_free(&m.path)) {
        checked += 1;
        // Walk the imports, remembering how each module was reached.
        let mut via: BTreeMap<&str, &str> = BTreeMap::new();
        let mut todo = vec![m.path.as_str()];
        while let Some(n) = todo.pop() {
            if let Some(what) = touches_vulkan(&modules[n]) {
                let mut chain = vec![n];
                while let Some(prev) = via.get(chain.last().unwrap()) {
                    chain.push(prev);
                }
                chain.reverse();
                panic!(
                    "device-free `{}` reaches Vulkan code (`{what}` in `{n}`) through {}",
                    m.path,
                    chain.join(" -> ")
                );
            }
            for t in &edges[n] {
                if !via.contains_key(t.as_str()) && t != &m.path {
                    via.insert(t, n);
                    todo.push(t);
                }
            }
        }
    }
    assert!(checked > 40, "only {checked} device-free modules found");
}

#[test]
fn errors_below_the_command_line_are_typed() {
    let modules = load();
    let mut found = Vec::new();
    for m in modules.values().filter(|m| m.path != "cli" && !is_ancestor("cli", &m.path)) {
        for (n, line) in m.code.lines().enumerate() {
            let squeezed: String = line.chars().filter(|c| !c.is_whitespace()).collect();
            if squeezed.contains(",String>") && squeezed.contains("Result<") {
                found.push(format!("{}:{}: {}", m.file.strip_prefix(root()).unwrap().display(), n + 1, line.trim()));
            }
        }
    }
    assert!(found.is_empty(), "Result<_, String> outside src/cli:\n{}", found.join("\n"));
}

#[test]
fn no_file_is_over_600_lines() {
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    rust_files(&root().join("tests"), &mut files);
    let long: Vec<String> = files
        .iter()
        .map(|f| (f, std::fs::read_to_string(f).unwrap().lines().count()))
        .filter(|(_, n)| *n > 600)
        .map(|(f, n)| format!("{}: {n} lines", f.strip_prefix(root()).unwrap().display()))
        .collect();
    assert!(long.is_empty(), "split these:\n{}", long.join("\n"));
}

#[test]
fn no_shader_only_includes_another() {
    fn shaders(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                shaders(&p, out);
            } else if p.extension().is_some_and(|x| x == "comp" || x == "vert" || x == "frag") {
                out.push(p);
            }
        }
    }
    let mut files = Vec::new();
    shaders(&root().join("src"), &mut files);
    assert!(files.len() > 40, "only {} shaders found", files.len());
    let stubs: Vec<String> = files
        .iter()
        .filter(|f| {
            let text = std::fs::read_to_string(f).unwrap();
            let body = text.lines().map(str::trim).filter(|l| {
                !l.is_empty() && !l.starts_with("//") && !l.starts_with("#version") && !l.starts_with("#extension")
            });
            body.clone().all(|l| l.starts_with("#include") || l.starts_with("#define"))
        })
        .map(|f| f.strip_prefix(root()).unwrap().display().to_string())
        .collect();
    assert!(stubs.is_empty(), "shaders that only include another file (make them variants):\n{}", stubs.join("\n"));
    // Nothing is left in the old shader folder.
    assert!(!root().join("shaders").exists(), "shaders live beside their technique's Rust, not in shaders/");
}

#[test]
fn every_shader_is_compiled_where_it_lives_with_its_variants() {
    use daylit::gpu::shaders::ALL;
    let mut files = Vec::new();
    fn walk(dir: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "comp" || x == "vert" || x == "frag") {
                let rel = p.strip_prefix(root().join("src/renderer")).unwrap();
                out.push(rel.to_string_lossy().replace('\\', "/"));
            }
        }
    }
    walk(&root().join("src/renderer"), &mut files);
    let keys: BTreeSet<(&str, &str)> = ALL.iter().map(|s| (s.path, s.variant)).collect();
    assert_eq!(keys.len(), ALL.len(), "each shader and variant once");
    for f in &files {
        assert!(keys.contains(&(f.as_str(), "")), "{f} is not in the shader table");
    }
    // The variants the techniques ask for, from the tables at the top of their shaders.
    for (path, variant) in [
        ("shadows/maps/blur.comp", "fp16"),
        ("shadows/maps/moments_gen.comp", "fp16"),
        ("sky/background.comp", "lut"),
        ("sky/sh.comp", "lut"),
        ("gbuffer/gbuffer.frag", "surface"),
        ("sky_light/radiosity/gather.comp", "culled"),
    ] {
        assert!(keys.contains(&(path, variant)), "{path} has no variant {variant}");
    }
    assert!(ALL.iter().all(|s| !s.spirv.is_empty() && s.spirv[0] == 0x0723_0203), "SPIR-V magic");
}
