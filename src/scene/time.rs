//! The scene's instant: a local wall-clock time in an IANA zone, or a UTC instant.

use chrono::{DateTime, LocalResult, NaiveDateTime, TimeZone, Utc};
use chrono_tz::Tz;

use crate::scene::description::TimeDesc;

/// Parses the `[time]` table. Errors name the key and the value that was wrong.
pub fn resolve(desc: &TimeDesc) -> Result<DateTime<Utc>, String> {
    match (&desc.local, &desc.tz, &desc.utc) {
        (None, None, Some(utc)) => parse_utc(utc).map_err(|e| format!("time.utc: {e}")),
        (Some(local), Some(tz), None) => {
            let zone = parse_zone(tz).map_err(|e| format!("time.tz: {e}"))?;
            let naive = parse_naive(local).map_err(|e| format!("time.local: {e}"))?;
            local_to_utc(naive, zone).map_err(|e| format!("time.local: {e}"))
        }
        (Some(_), None, None) => Err("time.local needs time.tz (an IANA zone such as \"Asia/Kuala_Lumpur\")".into()),
        _ => Err("[time] needs either `utc = \"YYYY-MM-DDTHH:MM:SSZ\"` or both `local` and `tz`".into()),
    }
}

pub fn parse_zone(name: &str) -> Result<Tz, String> {
    name.parse::<Tz>()
        .map_err(|_| format!("unknown time zone '{name}' (expected an IANA name such as \"Europe/Paris\")"))
}

pub fn parse_naive(text: &str) -> Result<NaiveDateTime, String> {
    for fmt in ["%Y-%m-%dT%H:%M:%S%.f", "%Y-%m-%dT%H:%M", "%Y-%m-%d %H:%M:%S%.f", "%Y-%m-%d %H:%M"] {
        if let Ok(t) = NaiveDateTime::parse_from_str(text, fmt) {
            return Ok(t);
        }
    }
    Err(format!("'{text}' is not a date-time of the form YYYY-MM-DDTHH:MM[:SS]"))
}

/// Accepts ISO 8601 with `Z` or an offset, and fractional seconds.
pub fn parse_utc(text: &str) -> Result<DateTime<Utc>, String> {
    if let Ok(t) = DateTime::parse_from_rfc3339(text) {
        return Ok(t.with_timezone(&Utc));
    }
    let trimmed = text.strip_suffix('Z').unwrap_or(text);
    parse_naive(trimmed)
        .map(|n| Utc.from_utc_datetime(&n))
        .map_err(|_| format!("'{text}' is not an ISO 8601 UTC instant such as 2011-05-14T02:16:00Z"))
}

/// A wall-clock time that occurs twice (the hour repeated when clocks go back) takes the
/// earlier instant; one that never occurs (skipped by a clock change) is an error.
pub fn local_to_utc(naive: NaiveDateTime, zone: Tz) -> Result<DateTime<Utc>, String> {
    match zone.from_local_datetime(&naive) {
        LocalResult::Single(t) => Ok(t.with_timezone(&Utc)),
        LocalResult::Ambiguous(early, _) => Ok(early.with_timezone(&Utc)),
        LocalResult::None => Err(format!("{naive} does not exist in {zone} (skipped by a clock change)")),
    }
}
