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
use rayon::prelude::*;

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
    first_line: usize,
    text: &'a str,
    rows: Vec<Result<Row, String>>,
    conditions: Vec<(Site, Atmosphere)>,
}

/// The body's lines in pieces of about `target` bytes, with each piece's first line number.
fn split_pieces(body: &str, first_line: usize, target: usize) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let (mut rest, mut line) = (body, first_line);
    while !rest.is_empty() {
        let cut = match rest.get(target..).and_then(|tail| tail.find('\n')) {
            Some(k) => target + k + 1,
            None => rest.len(),
        };
        let (piece, tail) = rest.split_at(cut);
        out.push((line, piece));
        line += piece.bytes().filter(|&b| b == b'\n').count();
        rest = tail;
    }
    out
}

/// A piece's lines (without '\r'), numbered, blank ones left out (the CSV reader skips them).
fn lines(first_line: usize, text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.split_terminator('\n')
        .enumerate()
        .map(move |(i, l)| (first_line + i, l.strip_suffix('\r').unwrap_or(l)))
        .filter(|(_, l)| !l.trim().is_empty())
}

fn parse_piece<'a>(first_line: usize, text: &'a str, slots: &[usize]) -> Piece<'a> {
    let mut conditions: Vec<(Site, Atmosphere)> = Vec::new();
    let mut previous: Option<[&str; 6]> = None;
    let rows = lines(first_line, text)
        .map(|(_, line)| {
            let (text, stamp) = fields(line, slots)?;
            if previous != Some(text) {
                conditions.push(parse_conditions(&text)?);
                previous = Some(text);
            }
            let when = match fast_utc(stamp) {
                Some(t) => t,
                None => parse_utc(stamp).map_err(|e| format!("timestamp_utc: {e}"))?,
            };
            Ok(Row {
                jd: series::julian_date(&when),
                seconds: when.timestamp(),
                nanos: when.timestamp_subsec_nanos(),
                conditions: (conditions.len() - 1) as u32,
            })
        })
        .collect();
    Piece { first_line, text, rows, conditions }
}

/// Runs the batch; None when the fast reader cannot take the file (the caller falls back).
pub fn run(input: &Path, output: &Path, keep_going: bool, exact: bool) -> Result<Option<usize>, String> {
    let name = input.display().to_string();
    let bytes = std::fs::read(input).map_err(|e| format!("{name}: {e}"))?;
    if bytes.contains(&b'"') {
        return Ok(None);
    }
    // Bad UTF-8: the general reader names its line.
    let Ok(text) = std::str::from_utf8(&bytes) else { return Ok(None) };
    let (header, body) = text.split_once('\n').unwrap_or((text, ""));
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
    let slots = &slots;
    let pieces: Vec<Piece> =
        split_pieces(body, 2, 1 << 16).into_par_iter().map(|(first, text)| parse_piece(first, text, slots)).collect();
    let mut failures = 0;
    // Line numbers are found again only in pieces with a bad row.
    for p in pieces.iter().filter(|p| p.rows.iter().any(|r| r.is_err())) {
        for ((number, _), row) in lines(p.first_line, p.text).zip(&p.rows) {
            if let Err(e) = row {
                let msg = format!("{name} line {number}: {e}");
                if !keep_going {
                    return Err(msg);
                }
                eprintln!("error: {msg}");
                failures += 1;
            }
        }
    }
    let series = if exact { Default::default() } else { series_by_delta_t(&pieces)? };
    let written: Vec<Result<Vec<u8>, String>> = pieces.par_iter().map(|p| solve_and_write(p, &series)).collect();
    let (mut writer, guard) = AtomicFile::create(output)?;
    let io = |e: std::io::Error| format!("{}: {e}", output.display());
    let mut head = String::from(header);
    for a in POSITION_COLUMNS.added {
        head.push(',');
        head.push_str(a);
    }
    head.push('\n');
    writer.write_all(head.as_bytes()).map_err(io)?;
    for w in written {
        writer.write_all(&w?).map_err(io)?;
    }
    guard.commit(writer)?;
    if failures > 0 {
        return Err(format!("{name}: {failures} row(s) failed (the others were written)"));
    }
    Ok(Some(pieces.iter().map(|p| p.rows.len()).sum()))
}

/// Per ΔT, a series over its instants' span where that needs fewer nodes than there are
/// instants (otherwise those rows take SPA per instant).
fn series_by_delta_t(pieces: &[Piece]) -> Result<std::collections::BTreeMap<u64, SunSeries>, String> {
    let mut spans: std::collections::BTreeMap<u64, (f64, f64, usize)> = Default::default();
    for p in pieces {
        for r in p.rows.iter().flatten() {
            let s = spans.entry(p.conditions[r.conditions as usize].1.delta_t_s.to_bits()).or_insert((
                f64::INFINITY,
                f64::NEG_INFINITY,
                0,
            ));
            *s = (s.0.min(r.jd), s.1.max(r.jd), s.2 + 1);
        }
    }
    let mut out = std::collections::BTreeMap::new();
    for (&bits, &(from, to, count)) in &spans {
        if SunSeries::nodes_for(from, to) < count as f64 {
            out.insert(bits, SunSeries::new(from, to, f64::from_bits(bits))?);
        }
    }
    Ok(out)
}

/// A piece's output lines: each input line with its results (empty for a bad row).
fn solve_and_write(p: &Piece, series: &std::collections::BTreeMap<u64, SunSeries>) -> Result<Vec<u8>, String> {
    let mut buf = Vec::with_capacity(p.text.len() * 2 + 64);
    let mut text = ryu::Buffer::new();
    let mut terms: Option<SiteTerms> = None;
    for ((_, line), row) in lines(p.first_line, p.text).zip(&p.rows) {
        buf.extend_from_slice(line.as_bytes());
        match row {
            Ok(r) => {
                let (site, atm) = &p.conditions[r.conditions as usize];
                let pos = match series.get(&atm.delta_t_s.to_bits()) {
                    Some(s) if s.covers(r.jd) => {
                        // Rows of a series mostly share their site: its terms once per run.
                        let t = match terms {
                            Some(t) if t.site == *site => t,
                            _ => *terms.insert(SiteTerms::new(site)),
                        };
                        s.position_with(&t, r.jd, atm)
                    }
                    _ => sun::spa::position(site, &r.when(), atm)?,
                };
                // The shortest text that reads back as the same f64 (Ryū).
                for v in [pos.zenith_deg, pos.apparent_zenith_deg, pos.azimuth_deg, pos.apparent_elevation_deg()] {
                    buf.push(b',');
                    buf.extend_from_slice(text.format(v).as_bytes());
                }
            }
            Err(_) => buf.extend_from_slice(b",,,,"),
        }
        buf.push(b'\n');
    }
    Ok(buf)
}

/// The required fields of a line but the timestamp (in `POSITION_COLUMNS` order: latitude,
/// longitude, elevation_m, pressure_hPa, temperature_C, delta_t), and the timestamp.
fn fields<'a>(line: &'a str, slots: &[usize]) -> Result<([&'a str; 6], &'a str), String> {
    let mut found: [Option<&str>; 7] = [None; 7];
    for (i, f) in line.split(',').enumerate().take(slots.len()) {
        if let Some(slot) = found.get_mut(slots[i]) {
            *slot = Some(f.trim());
        }
    }
    let get =
        |k: usize| found[k].ok_or_else(|| format!("column {} is missing on this row", POSITION_COLUMNS.required[k]));
    let (latitude, longitude, elevation, stamp) = (get(0)?, get(1)?, get(2)?, get(3)?);
    Ok(([latitude, longitude, elevation, get(4)?, get(5)?, get(6)?], stamp))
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

/// `YYYY-MM-DDTHH:MM:SS[.fraction][Z]`, the batches' usual form, without the general parser;
/// None for anything else (which the general parser then reads or rejects).
fn fast_utc(s: &str) -> Option<DateTime<Utc>> {
    let b = s.strip_suffix('Z').unwrap_or(s).as_bytes();
    if b.len() < 19 || b[4] != b'-' || b[7] != b'-' || b[10] != b'T' || b[13] != b':' || b[16] != b':' {
        return None;
    }
    let digits = |r: std::ops::Range<usize>| -> Option<u32> {
        b[r].iter().try_fold(0u32, |acc, &c| c.is_ascii_digit().then(|| acc * 10 + (c - b'0') as u32))
    };
    let (year, month, day) = (digits(0..4)? as i32, digits(5..7)?, digits(8..10)?);
    let (hour, minute, second) = (digits(11..13)?, digits(14..16)?, digits(17..19)?);
    let mut nanos = 0u32;
    if b.len() > 19 {
        if b[19] != b'.' || b.len() == 20 || b.len() > 29 {
            return None;
        }
        let frac = &b[20..];
        let value = digits(20..b.len())?;
        nanos = value * 10u32.pow(9 - frac.len() as u32);
    }
    let date = chrono::NaiveDate::from_ymd_opt(year, month, day)?;
    let time = chrono::NaiveTime::from_hms_nano_opt(hour, minute, second, nanos).filter(|_| second < 60)?;
    Some(DateTime::from_naive_utc_and_offset(date.and_time(time), Utc))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fast_timestamp_reader_agrees_with_the_general_one() {
        for s in
            ["2011-05-14T02:16:00Z", "2024-02-29T23:59:59.5Z", "1999-12-31T00:00:00.123456789", "2030-01-01T12:00:00"]
        {
            assert_eq!(fast_utc(s), Some(parse_utc(s).unwrap()), "{s}");
        }
        for s in [
            "2023-02-29T00:00:00Z",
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
