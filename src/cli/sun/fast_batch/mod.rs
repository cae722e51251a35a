//! `daylit sun --batch` with SPA, fast: the file goes through a pipeline (a reader thread, a
//! solver per core, the writer putting the pieces out in order), and the instants share SPA's
//! time part through a `SunSeries` per ΔT (`--exact`: SPA per instant, as before). A file the
//! fast reader cannot take (a quoted field, bad UTF-8) goes through the general CSV batch
//! (`batch::run_files`), row by row, with the same results; so does any algorithm but SPA.
//! The pieces' parsing is in `parse`.
//!
//! Errors are the general batch's: the first bad row stops the run with its line number, or
//! with `--keep-going` every bad row is reported, written with empty results, and the run
//! fails at the end.

mod parse;

use std::io::Write as _;
use std::path::Path;

use self::parse::parse_piece;
use crate::cli::sun::POSITION_COLUMNS;
use crate::output::atomic;
use crate::output::atomic::AtomicFile;
use crate::sun;
use crate::sun::series::{SiteTerms, SunSeries};

/// Reads a file in pieces of whole lines of about `target` bytes, each in its own buffer (cut
/// after a '\n', which no UTF-8 sequence contains, so each piece can be checked alone), so
/// that the first pieces are solved while the rest is still being read.
struct PieceReader {
    file: std::fs::File,
    carry: Vec<u8>,
    done: bool,
    target: usize,
}

impl PieceReader {
    fn next(&mut self, mut buf: Vec<u8>) -> std::io::Result<Option<Vec<u8>>> {
        use std::io::Read as _;
        buf.clear();
        buf.append(&mut self.carry);
        // Up to the target and a line more (short only at the end of the file); a line longer
        // than a piece is read on to its end.
        let mut scanned = 0;
        while !self.done && (buf.len() < self.target || !buf[scanned..].contains(&b'\n')) {
            scanned = buf.len();
            let want = (self.target.saturating_sub(buf.len()) + 4096) as u64;
            let n = std::io::Read::by_ref(&mut self.file).take(want).read_to_end(&mut buf)?;
            self.done = (n as u64) < want;
        }
        if buf.is_empty() {
            return Ok(None);
        }
        if !self.done {
            // The partial last line waits for the next piece.
            if let Some(k) = buf.iter().rposition(|&b| b == b'\n') {
                self.carry.extend_from_slice(&buf[k + 1..]);
                buf.truncate(k + 1);
            }
        }
        Ok(Some(buf))
    }
}

/// Runs the batch; None when the fast reader cannot take the file (the caller falls back).
pub fn run(input: &Path, output: &Path, keep_going: bool, exact: bool) -> Result<Option<usize>, String> {
    let name = input.display().to_string();
    let file = std::fs::File::open(input).map_err(|e| format!("{name}: {e}"))?;
    let mut reader = PieceReader { file, carry: Vec::new(), done: false, target: 1 << 16 };
    let read_error = |e: std::io::Error| format!("{name}: {e}");
    let mut first = reader.next(Vec::new()).map_err(read_error)?.unwrap_or_default();
    // The header line, whole (a header longer than a piece reads on).
    while !first.contains(&b'\n') {
        match reader.next(Vec::new()).map_err(read_error)? {
            Some(more) => first.extend_from_slice(&more),
            None => break,
        }
    }
    let cut = first.iter().position(|&b| b == b'\n').map_or(first.len(), |k| k + 1);
    let body = first.split_off(cut);
    // A quote or bad UTF-8: the general reader takes the file (and names a bad line).
    let Ok(header) = std::str::from_utf8(&first) else { return Ok(None) };
    if header.contains('"') {
        return Ok(None);
    }
    let header = header.strip_suffix('\n').unwrap_or(header);
    let header = header.strip_suffix('\r').unwrap_or(header);
    let headers: Vec<&str> = header.split(',').collect();
    let column = |c: &str| headers.iter().position(|h| h.trim() == c);
    let missing: Vec<&str> = POSITION_COLUMNS.required.iter().copied().filter(|c| column(c).is_none()).collect();
    if !missing.is_empty() {
        return Err(format!(
            "{name}: missing column(s) {} (the header line has: {})",
            missing.join(", "),
            headers.join(",")
        ));
    }
    // Per field of a line, the slot of the required column it holds (or none).
    let mut slots = vec![usize::MAX; headers.len()];
    for (slot, c) in POSITION_COLUMNS.required.iter().enumerate() {
        slots[column(c).unwrap_or(0)] = slot;
    }
    let mut head = String::from(header);
    for a in POSITION_COLUMNS.added {
        head.push(',');
        head.push_str(a);
    }
    head.push('\n');
    let mut body = Some(body).filter(|b| !b.is_empty());
    let pieces = move |spare: Vec<u8>| match body.take() {
        Some(b) => Ok(Some(b)),
        None => reader.next(spare).map_err(read_error),
    };
    let solve = |bytes: &[u8], buf: &mut Vec<u8>| solve_piece(bytes, &slots, exact, buf);
    let Some(done) = write_in_order(output, head.as_bytes(), pieces, solve, |line, error| {
        let msg = format!("{name} line {line}: {error}");
        if !keep_going {
            return Err(msg);
        }
        eprintln!("error: {msg}");
        Ok(())
    })?
    else {
        return Ok(None);
    };
    if done.failures > 0 {
        return Err(format!("{name}: {} row(s) failed (the others were written)", done.failures));
    }
    Ok(Some(done.rows))
}

/// One piece solved: its output lines, what the writer needs to number its lines, and its bad
/// rows (the index of the line in the piece, and what was wrong).
struct Solved {
    newlines: usize,
    rows: usize,
    errors: Vec<(usize, String)>,
}

/// What `write_in_order` wrote.
struct Written {
    rows: usize,
    failures: usize,
}

/// Writes `head` and then each piece's output, in the pieces' order, to `output` (atomically).
/// One thread reads the pieces (`next_piece`, given a spent buffer to fill); a solver per core
/// takes them in order; this thread writes the ones done, reporting their bad rows by line
/// number through `bad_row` (which stops the run by returning an error), and starts their
/// write-back to disk, so that little is left to flush when the last piece is written. Spent
/// buffers go back to the reader and the solvers (fresh memory costs a page fault per 4 KiB).
/// None: a piece the fast reader cannot take (nothing is written).
fn write_in_order(
    output: &Path,
    head: &[u8],
    mut next_piece: impl FnMut(Vec<u8>) -> Result<Option<Vec<u8>>, String> + Send,
    solve: impl Fn(&[u8], &mut Vec<u8>) -> Option<Solved> + Sync,
    mut bad_row: impl FnMut(usize, &str) -> Result<(), String>,
) -> Result<Option<Written>, String> {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::{mpsc, Mutex};
    let (mut writer, guard) = AtomicFile::create(output)?;
    let io = |e: std::io::Error| format!("{}: {e}", output.display());
    writer.write_all(head).map_err(io)?;
    let stop = &AtomicBool::new(false);
    let spare_in: &Mutex<Vec<Vec<u8>>> = &Default::default();
    let spare_out: &Mutex<Vec<Vec<u8>>> = &Default::default();
    let take = |pool: &Mutex<Vec<Vec<u8>>>| pool.lock().ok().and_then(|mut p| p.pop()).unwrap_or_default();
    let give = |pool: &Mutex<Vec<Vec<u8>>>, buf: Vec<u8>| {
        if let Ok(mut p) = pool.lock() {
            p.push(buf);
        }
    };
    let (piece_tx, piece_rx) = mpsc::sync_channel::<(usize, Vec<u8>)>(8);
    let piece_rx = Mutex::new(piece_rx);
    let (done_tx, done_rx) = mpsc::channel::<(usize, Option<(Solved, Vec<u8>)>)>();
    let mut done = Written { rows: 0, failures: 0 };
    let (read, written) = std::thread::scope(|scope| {
        let reader =
            std::thread::Builder::new().name("sun-read".into()).spawn_scoped(scope, move || -> Result<(), String> {
                for i in 0.. {
                    if stop.load(Ordering::Relaxed) {
                        break;
                    }
                    let Some(piece) = next_piece(take(spare_in))? else { break };
                    if piece_tx.send((i, piece)).is_err() {
                        break;
                    }
                }
                drop(piece_tx);
                Ok(())
            });
        // The queue's lock is let go before the piece is solved (a function's temporaries
        // end with it; a `while let` scrutinee's would live through the loop's body).
        let next = |rx: &Mutex<mpsc::Receiver<(usize, Vec<u8>)>>| rx.lock().ok()?.recv().ok();
        let mut solvers = 0;
        for _ in 0..rayon::current_num_threads().max(1) {
            let done_tx = done_tx.clone();
            let (piece_rx, solve) = (&piece_rx, &solve);
            let solver = std::thread::Builder::new().name("sun-solve".into());
            let spawned = solver.spawn_scoped(scope, move || {
                while let Some((i, piece)) = next(piece_rx) {
                    // Once stopped, pieces are taken and dropped until the reader stops too (so
                    // that it never waits on a full queue).
                    if stop.load(Ordering::Relaxed) {
                        continue;
                    }
                    let mut buf = take(spare_out);
                    let out = solve(&piece, &mut buf).map(|s| (s, buf));
                    give(spare_in, piece);
                    let _ = done_tx.send((i, out));
                }
            });
            solvers += usize::from(spawned.is_ok());
        }
        drop(done_tx);
        let reader = match reader {
            Ok(r) if solvers > 0 => r,
            Ok(_) | Err(_) => {
                // No solver: the reader is stopped and its queue drained, so that it ends.
                stop.store(true, Ordering::Relaxed);
                while next(&piece_rx).is_some() {}
                return (Err("cannot start the batch's threads".to_string()), Ok(false));
            }
        };
        let mut waiting = std::collections::BTreeMap::new();
        let (mut due, mut line, mut flushed_to, mut offset) = (0, 2, 0u64, head.len() as u64);
        let result = (|| -> Result<bool, String> {
            for (i, out) in done_rx.iter() {
                waiting.insert(i, out);
                while let Some(out) = waiting.remove(&due) {
                    let Some((solved, out)) = out else { return Ok(false) };
                    for (index, error) in &solved.errors {
                        bad_row(line + index, error)?;
                    }
                    done.failures += solved.errors.len();
                    done.rows += solved.rows;
                    line += solved.newlines;
                    writer.write_all(&out).map_err(io)?;
                    offset += out.len() as u64;
                    due += 1;
                    give(spare_out, out);
                }
                if offset - flushed_to >= 1 << 20 {
                    writer.flush().map_err(io)?;
                    atomic::start_writeback(writer.get_ref(), flushed_to, offset - flushed_to);
                    flushed_to = offset;
                }
            }
            Ok(true)
        })();
        if !matches!(result, Ok(true)) {
            stop.store(true, Ordering::Relaxed);
            // Unblock the solvers and the reader: nothing more is taken.
            while done_rx.try_recv().is_ok() {}
        }
        drop(done_rx);
        let read = reader.join().unwrap_or_else(|_| Err("the reader thread failed".into()));
        (read, result)
    });
    if !written? {
        return Ok(None);
    }
    read?;
    guard.commit(writer)?;
    Ok(Some(done))
}

/// A piece parsed and solved into `buf`: each input line with its results (empty for a bad
/// row). Its instants share SPA's time part through a `SunSeries` per ΔT over the piece's own
/// span, where that needs fewer nodes than there are instants (otherwise, and with `exact`,
/// SPA per instant). The nodes lie on one grid whatever the span, so pieces agree where they
/// meet. None where the fast reader cannot take the piece.
fn solve_piece(bytes: &[u8], slots: &[usize], exact: bool, buf: &mut Vec<u8>) -> Option<Solved> {
    let p = parse_piece(bytes, slots)?;
    let mut errors: Vec<(usize, String)> = p
        .lines
        .iter()
        .zip(&p.rows)
        .filter_map(|(&(index, _, _), r)| Some((index as usize, r.as_ref().err()?.clone())))
        .collect();
    let mut series: Vec<(u64, SunSeries)> = Vec::new();
    if !exact {
        for &(bits, span) in &p.spans {
            if SunSeries::nodes_for(span.from, span.to) < span.count as f64 {
                // A span SPA cannot take: its rows go to SPA one by one, which names each.
                if let Ok(s) = SunSeries::new(span.from, span.to, f64::from_bits(bits)) {
                    series.push((bits, s));
                }
            }
        }
    }
    // A row's four results take about as many bytes as the row.
    buf.clear();
    buf.reserve(p.text.len() * 5 / 2 + 64);
    let mut text = ryu::Buffer::new();
    let mut terms: Option<SiteTerms> = None;
    for (&(index, start, end), row) in p.lines.iter().zip(&p.rows) {
        buf.extend_from_slice(&p.text.as_bytes()[start as usize..end as usize]);
        let position = row.as_ref().ok().map(|r| {
            let (site, atm) = &p.conditions[r.conditions as usize];
            match series.iter().find(|(bits, _)| *bits == atm.delta_t_s.to_bits()) {
                Some((_, s)) if s.covers(r.jd) => {
                    // Rows of a series mostly share their site: its terms once per piece.
                    let t = match terms {
                        Some(t) if t.site == *site => t,
                        _ => *terms.insert(SiteTerms::new(site)),
                    };
                    Ok(s.position_with(&t, r.jd, atm))
                }
                _ => sun::spa::position(site, &r.when(), atm),
            }
        });
        match position {
            Some(Ok(pos)) => {
                // The shortest text that reads back as the same f64 (Ryū). Below the horizon
                // there is no refraction: the apparent zenith's text is the zenith's.
                buf.push(b',');
                let zenith = text.format(pos.zenith_deg).as_bytes();
                buf.extend_from_slice(zenith);
                buf.push(b',');
                if pos.apparent_zenith_deg.to_bits() == pos.zenith_deg.to_bits() {
                    buf.extend_from_within(buf.len() - 1 - zenith.len()..buf.len() - 1);
                } else {
                    buf.extend_from_slice(text.format(pos.apparent_zenith_deg).as_bytes());
                }
                for v in [pos.azimuth_deg, pos.apparent_elevation_deg()] {
                    buf.push(b',');
                    buf.extend_from_slice(text.format(v).as_bytes());
                }
            }
            Some(Err(e)) => {
                errors.push((index as usize, e.to_string()));
                buf.extend_from_slice(b",,,,");
            }
            None => buf.extend_from_slice(b",,,,"),
        }
        buf.push(b'\n');
    }
    errors.sort_by_key(|(index, _)| *index);
    Some(Solved { newlines: p.newlines, rows: p.rows.len(), errors })
}
