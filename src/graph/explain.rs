//! `--explain`: each pass as scheduled or skipped, with the reason, and the memory each
//! scheduled pass touches (from the declarations).

use std::fmt::Write as _;

use crate::graph;
use crate::graph::CompiledGraph;
use crate::profile::human_bytes;

pub fn explain<C>(graph: &CompiledGraph<C>) -> String {
    let mut rows: Vec<(u32, String)> = Vec::new();
    let name = |r: &graph::ResourceId| graph.resources[r.0 as usize].name.clone();
    let memory = graph.memory();
    for (p, (_, m)) in graph.scheduled.iter().zip(&memory.passes) {
        let reads: Vec<String> =
            p.accesses.iter().filter(|(_, a)| a.info().reads && !a.info().writes).map(|(r, _)| name(r)).collect();
        let writes: Vec<String> = p.accesses.iter().filter(|(_, a)| a.info().writes).map(|(r, _)| name(r)).collect();
        let mut line = format!("scheduled {:<24} [{}]", p.name, p.effect.name());
        if !reads.is_empty() {
            write!(line, " reads {}", reads.join(", ")).unwrap();
        }
        if !writes.is_empty() {
            write!(line, "; writes {}", writes.join(", ")).unwrap();
        }
        if !p.barriers.is_empty() {
            write!(line, "; {} barrier(s)", p.barriers.len()).unwrap();
        }
        for note in &p.notes {
            write!(line, "\n          {:<24} {note}", "").unwrap();
        }
        write!(
            line,
            "\n          {:<24} memory: reads {}, writes {}, transient alive {}",
            "",
            human_bytes(m.read),
            human_bytes(m.written),
            human_bytes(m.transient_alive)
        )
        .unwrap();
        rows.push((p.id.0, line));
    }
    for p in &graph.skipped {
        rows.push((p.id.0, format!("skipped   {:<24} [{}] {}", p.name, p.effect.name(), p.reason)));
    }
    for p in &graph.reused {
        rows.push((p.id.0, format!("reused    {:<24} [{}] {}", p.name, p.effect.name(), p.reason)));
    }
    rows.sort_by_key(|(id, _)| *id);
    let mut out: String = rows.into_iter().map(|(_, l)| l + "\n").collect();
    writeln!(out, "memory: {}", memory.summary()).unwrap();
    out
}
