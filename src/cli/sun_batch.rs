//! `daylit sun --batch` with SPA, fast: the file is read whole, its rows parsed, solved and
//! written back on every core, and the instants share SPA's time part through a `SunSeries`
//! per ΔT (`--exact`: SPA per instant, as before). A file the fast reader cannot take (a
//! quoted field) goes through the general CSV batch (`batch::run_files`), row by row, with the
//! same results; so does any algorithm but SPA.
//!
//! Errors are the general batch's: the first bad row stops the run with its line number, or
//! with `--keep-going` every bad row is reported, written with empty results, and the run
//! fails at the end.

use std::io::Write as _;
use std::path::Path;

use chrono::{DateTime, Utc};

use super::sun::POSITION_COLUMNS;
use crate::output::atomic::AtomicFile;
use crate::scene::time::parse_utc;
use crate::sun::series::{self, SiteTerms, SunSeries};
use crate::sun::{self, Atmosphere, Site};

/// One parsed row, compact: the instant, and which of its piece's sites and atmospheres.
#[derive(Debug, Clone, Copy)]
struct Row {
    jd: f64,
    seconds: i64,
    nanos: u32,
    conditions: u32,
}

impl Row {
    fn when(&self) -> DateTime<Utc> {
        DateTime::from_timestamp(self.seconds, self.nanos).unwrap_or_default()
    }
}

/// Whole lines of the body, parsed on one core: the rows of its non-blank lines, the
/// sites and atmospheres they use (a time series repeats one), and each ΔT's span.
struct Piece<'a> {
    text: &'a str,
    /// '\n's in `text` (for the next piece's first line number).
    newlines: usize,
    rows: Vec<Result<Row, String>>,
    /// Per row, its line: the index of the line in the piece and its byte range in `text`.
    lines: Vec<(u32, u32, u32)>,
    conditions: Vec<(Site, Atmosphere)>,
    /// Per ΔT (its bits), the earliest and latest Julian date and the number of rows.
    spans: Vec<(u64, Span)>,
}

/// The instants one ΔT's rows cover.
#[derive(Debug, Clone, Copy)]
struct Span {
    from: f64,
    to: f64,
    count: usize,
}

impl Span {
    fn merge(self, other: Span) -> Span {
        Span { from: self.from.min(other.from), to: self.to.max(other.to), count: self.count + other.count }
    }
}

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

/// The offsets of the ',' and '\n' in `bytes`, found eight bytes at a time (SWAR: a byte
/// equal to the sought one sets its top bit in the mask, exactly), so that a CSV line's
/// fields are cut without looking at its bytes again.
fn separators(bytes: &[u8]) -> Vec<u32> {
    const LOW7: u64 = 0x7f7f_7f7f_7f7f_7f7f;
    // 0x80 in each byte of `v` that is zero, and 0 elsewhere (no borrow between bytes).
    let zero_bytes = |v: u64| !(((v & LOW7).wrapping_add(LOW7)) | v | LOW7);
    let (comma, newline) = (u64::from_ne_bytes([b','; 8]), u64::from_ne_bytes([b'\n'; 8]));
    let mut out = Vec::with_capacity(bytes.len() / 6);
    let words = bytes.chunks_exact(8);
    let tail = words.remainder();
    for (k, word) in words.enumerate() {
        let v = u64::from_le_bytes(word.try_into().unwrap_or_default());
        let mut mask = zero_bytes(v ^ comma) | zero_bytes(v ^ newline);
        while mask != 0 {
            out.push((k * 8 + mask.trailing_zeros() as usize / 8) as u32);
            mask &= mask - 1;
        }
    }
    let base = bytes.len() - tail.len();
    out.extend(tail.iter().enumerate().filter(|(_, &b)| b == b',' || b == b'\n').map(|(i, _)| (base + i) as u32));
    out
}

/// A piece's lines (without '\r'), numbered from 0, blank ones left out (the CSV reader
/// skips them): each line's byte range and the offsets of its commas, from `separators`.
fn lines<'a>(text: &'a str, separators: &'a [u32]) -> impl Iterator<Item = (usize, usize, usize, &'a [u32])> + 'a {
    let bytes = text.as_bytes();
    let (mut start, mut next, mut number) = (0usize, 0usize, 0usize);
    std::iter::from_fn(move || {
        while start < bytes.len() {
            let first_comma = next;
            while next < separators.len() && bytes[separators[next] as usize] == b',' {
                next += 1;
            }
            let commas = &separators[first_comma..next];
            let end = separators.get(next).map_or(bytes.len(), |&e| e as usize);
            next += 1;
            let trimmed = if end > start && bytes[end - 1] == b'\r' { end - 1 } else { end };
            let (this, from) = (number, start);
            (start, number) = (end + 1, number + 1);
            if !trim(&text[from..trimmed]).is_empty() {
                // A '\r' before the end is a field's own: only the line's last is cut.
                return Some((this, from, trimmed, commas));
            }
        }
        None
    })
}

/// A piece parsed, or None where the fast reader cannot take it (a quote, bad UTF-8).
fn parse_piece<'a>(bytes: &'a [u8], slots: &[usize]) -> Option<Piece<'a>> {
    if bytes.contains(&b'"') {
        return None;
    }
    let text = std::str::from_utf8(bytes).ok()?;
    let newlines = bytes.iter().filter(|&&b| b == b'\n').count();
    let mut conditions: Vec<(Site, Atmosphere)> = Vec::new();
    let mut previous: Option<[&str; 6]> = None;
    let mut line_ranges = Vec::with_capacity(newlines + 1);
    let separators = separators(bytes);
    let mut rows: Vec<Result<Row, String>> = Vec::with_capacity(newlines + 1);
    rows.extend(lines(text, &separators).map(|(index, start, end, commas)| {
        line_ranges.push((index as u32, start as u32, end as u32));
        let (text, stamp) = fields(text, start, end, commas, slots)?;
        if previous != Some(text) {
            conditions.push(parse_conditions(&text)?);
            previous = Some(text);
        }
        let (seconds, nanos) = match fast_utc(stamp) {
            Some(t) => t,
            None => {
                let when = parse_utc(stamp).map_err(|e| format!("timestamp_utc: {e}"))?;
                (when.timestamp(), when.timestamp_subsec_nanos())
            }
        };
        Ok(Row {
            jd: series::julian_date_from_unix(seconds, nanos),
            seconds,
            nanos,
            conditions: (conditions.len() - 1) as u32,
        })
    }));
    let mut spans: Vec<(u64, Span)> = Vec::new();
    for r in rows.iter().flatten() {
        let bits = conditions[r.conditions as usize].1.delta_t_s.to_bits();
        let one = Span { from: r.jd, to: r.jd, count: 1 };
        match spans.iter_mut().find(|(b, _)| *b == bits) {
            Some((_, s)) => *s = s.merge(one),
            None => spans.push((bits, one)),
        }
    }
    Some(Piece { text, newlines, rows, lines: line_ranges, conditions, spans })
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
                    crate::output::atomic::start_writeback(writer.get_ref(), flushed_to, offset - flushed_to);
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
                errors.push((index as usize, e));
                buf.extend_from_slice(b",,,,");
            }
            None => buf.extend_from_slice(b",,,,"),
        }
        buf.push(b'\n');
    }
    errors.sort_by_key(|(index, _)| *index);
    Some(Solved { newlines: p.newlines, rows: p.rows.len(), errors })
}

/// The required fields of a line (`text[start..end]`, its commas at `commas`) but the
/// timestamp (in `POSITION_COLUMNS` order: latitude, longitude, elevation_m, pressure_hPa,
/// temperature_C, delta_t), and the timestamp.
fn fields<'a>(
    text: &'a str,
    start: usize,
    end: usize,
    commas: &[u32],
    slots: &[usize],
) -> Result<([&'a str; 6], &'a str), String> {
    let mut found: [Option<&str>; 7] = [None; 7];
    let ends = commas.iter().map(|&c| c as usize).chain(std::iter::once(end));
    let mut from = start;
    for (&slot, to) in slots.iter().zip(ends) {
        if let Some(found) = found.get_mut(slot) {
            *found = Some(trim(&text[from..to]));
        }
        from = to + 1;
    }
    let get =
        |k: usize| found[k].ok_or_else(|| format!("column {} is missing on this row", POSITION_COLUMNS.required[k]));
    let (latitude, longitude, elevation, stamp) = (get(0)?, get(1)?, get(2)?, get(3)?);
    Ok(([latitude, longitude, elevation, get(4)?, get(5)?, get(6)?], stamp))
}

/// `str::trim`, without its scan where both ends are ASCII and not white space (the usual case).
fn trim(field: &str) -> &str {
    let plain = |b: Option<&u8>| b.is_some_and(|&b| b.is_ascii() && !(b as char).is_whitespace());
    let b = field.as_bytes();
    if plain(b.first()) && plain(b.last()) {
        field
    } else {
        field.trim()
    }
}

fn parse_conditions(text: &[&str; 6]) -> Result<(Site, Atmosphere), String> {
    const NAMES: [&str; 6] = ["latitude", "longitude", "elevation_m", "pressure_hPa", "temperature_C", "delta_t"];
    let mut v = [0.0; 6];
    for k in 0..6 {
        v[k] = super::batch::parse_number(NAMES[k], text[k])?;
    }
    let site = Site::new(v[0], v[1], v[2])?;
    let atm = Atmosphere { pressure_hpa: v[3], temperature_c: v[4], delta_t_s: v[5] };
    atm.check()?;
    Ok((site, atm))
}

/// `YYYY-MM-DDTHH:MM:SS[.fraction][Z]`, the batches' usual form, as Unix seconds and
/// nanoseconds, without the general parser; None for anything else (which the general parser
/// then reads or rejects).
fn fast_utc(s: &str) -> Option<(i64, u32)> {
    let b = s.strip_suffix('Z').unwrap_or(s).as_bytes();
    if b.len() < 19 || b[4] != b'-' || b[7] != b'-' || b[10] != b'T' || b[13] != b':' || b[16] != b':' {
        return None;
    }
    let digits = |r: std::ops::Range<usize>| -> Option<u32> {
        b[r].iter().try_fold(0u32, |acc, &c| c.is_ascii_digit().then(|| acc * 10 + (c - b'0') as u32))
    };
    let (year, month, day) = (digits(0..4)? as i64, digits(5..7)?, digits(8..10)?);
    let (hour, minute, second) = (digits(11..13)?, digits(14..16)?, digits(17..19)?);
    let mut nanos = 0u32;
    if b.len() > 19 {
        if b[19] != b'.' || b.len() == 20 || b.len() > 29 {
            return None;
        }
        nanos = digits(20..b.len())? * 10u32.pow(9 - (b.len() - 20) as u32);
    }
    let leap = year % 4 == 0 && (year % 100 != 0 || year % 400 == 0);
    let month_days = [31, if leap { 29 } else { 28 }, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31];
    if !(1..=12).contains(&month) || day == 0 || day > month_days[month as usize - 1] {
        return None;
    }
    if hour > 23 || minute > 59 || second > 59 {
        return None;
    }
    let seconds = days_from_civil(year, month, day) * 86_400 + i64::from(hour * 3600 + minute * 60 + second);
    Some((seconds, nanos))
}

/// Days from 1970-01-01 to a proleptic Gregorian date (Hinnant's `days_from_civil`).
fn days_from_civil(year: i64, month: u32, day: u32) -> i64 {
    let y = if month <= 2 { year - 1 } else { year };
    let era = y.div_euclid(400);
    let year_of_era = y - era * 400;
    let day_of_year = i64::from((153 * ((month + 9) % 12) + 2) / 5 + day - 1);
    let day_of_era = year_of_era * 365 + year_of_era / 4 - year_of_era / 100 + day_of_year;
    era * 146_097 + day_of_era - 719_468
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn separators_are_every_comma_and_newline() {
        let text = b"a,b\n,,x\r\n\n\xc3\xa9,1234567,89\n,\n".repeat(3);
        for end in 0..text.len() {
            let expected: Vec<u32> =
                (0..end).filter(|&i| text[i] == b',' || text[i] == b'\n').map(|i| i as u32).collect();
            assert_eq!(separators(&text[..end]), expected, "{end}");
        }
    }

    #[test]
    fn the_fast_timestamp_reader_agrees_with_the_general_one() {
        for s in [
            "2011-05-14T02:16:00Z",
            "2024-02-29T23:59:59.5Z",
            "1999-12-31T00:00:00.123456789",
            "2030-01-01T12:00:00",
            "2000-02-29T00:00:00Z",
            "0001-01-01T00:00:00Z",
            "1969-12-31T23:59:59.999Z",
            "9999-12-31T23:59:59Z",
        ] {
            let t = parse_utc(s).unwrap();
            assert_eq!(fast_utc(s), Some((t.timestamp(), t.timestamp_subsec_nanos())), "{s}");
        }
        for s in [
            "2023-02-29T00:00:00Z",
            "1900-02-29T00:00:00Z",
            "2024-04-31T00:00:00Z",
            "2024-00-10T00:00:00Z",
            "2024-01-00T00:00:00Z",
            "2024-01-01T12:60:00Z",
            "2024-13-01T00:00:00Z",
            "2024-01-01T24:00:00Z",
            "2024-01-01 00:00:00",
            "2024-01-01T00:00:60Z",
            "2024-01-01T00:00:00.Z",
            "x",
        ] {
            assert_eq!(fast_utc(s), None, "{s}");
        }
    }
}
