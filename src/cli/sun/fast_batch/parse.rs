//! The fast batch's parsing: a piece of whole lines cut into rows through a SWAR index of its
//! separators, each row's fields, sites and atmospheres (shared by a time series' rows), and
//! the usual timestamp form read without the general parser.

use chrono::{DateTime, Utc};

use crate::cli::batch;
use crate::cli::sun::POSITION_COLUMNS;
use crate::scene::time::parse_utc;
use crate::sun::series;
use crate::sun::{Atmosphere, Site};

/// One parsed row, compact: the instant, and which of its piece's sites and atmospheres.
#[derive(Debug, Clone, Copy)]
pub(super) struct Row {
    pub(super) jd: f64,
    pub(super) seconds: i64,
    pub(super) nanos: u32,
    pub(super) conditions: u32,
}

impl Row {
    pub(super) fn when(&self) -> DateTime<Utc> {
        DateTime::from_timestamp(self.seconds, self.nanos).unwrap_or_default()
    }
}

/// Whole lines of the body, parsed on one core: the rows of its non-blank lines, the
/// sites and atmospheres they use (a time series repeats one), and each ΔT's span.
pub(super) struct Piece<'a> {
    pub(super) text: &'a str,
    /// '\n's in `text` (for the next piece's first line number).
    pub(super) newlines: usize,
    pub(super) rows: Vec<Result<Row, String>>,
    /// Per row, its line: the index of the line in the piece and its byte range in `text`.
    pub(super) lines: Vec<(u32, u32, u32)>,
    pub(super) conditions: Vec<(Site, Atmosphere)>,
    /// Per ΔT (its bits), the earliest and latest Julian date and the number of rows.
    pub(super) spans: Vec<(u64, Span)>,
}

/// The instants one ΔT's rows cover.
#[derive(Debug, Clone, Copy)]
pub(super) struct Span {
    pub(super) from: f64,
    pub(super) to: f64,
    pub(super) count: usize,
}

impl Span {
    fn merge(self, other: Span) -> Span {
        Span { from: self.from.min(other.from), to: self.to.max(other.to), count: self.count + other.count }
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
pub(super) fn parse_piece<'a>(bytes: &'a [u8], slots: &[usize]) -> Option<Piece<'a>> {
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
        v[k] = batch::parse_number(NAMES[k], text[k])?;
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
    use crate::cli::sun::fast_batch::parse::*;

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
