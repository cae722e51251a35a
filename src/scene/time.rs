//! The scene's instant: a local wall-clock time in an IANA zone, or a UTC instant.

use chrono::{DateTime, LocalResult, NaiveDateTime, TimeZone, Utc};
use chrono_tz::Tz;

use crate::scene::description::TimeDesc;

/// A time the scene or a command line gives that cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TimeError {
    /// `key`'s value is wrong (`time.tz: unknown time zone ...`).
    #[error("{key}: {error}")]
    Key { key: &'static str, error: Box<TimeError> },
    #[error("unknown time zone '{0}' (expected an IANA name such as \"Europe/Paris\")")]
    UnknownZone(String),
    #[error("'{0}' is not a date-time of the form YYYY-MM-DDTHH:MM[:SS]")]
    NotADateTime(String),
    #[error("'{0}' is not an ISO 8601 UTC instant such as 2011-05-14T02:16:00Z")]
    NotAnInstant(String),
    #[error("{local} does not exist in {zone} (skipped by a clock change)")]
    SkippedByClockChange { local: NaiveDateTime, zone: Tz },
    /// The `[time]` table names neither a UTC instant nor a local time with its zone.
    #[error("{0}")]
    Incomplete(&'static str),
}

crate::message_of!(TimeError);

fn key(key: &'static str) -> impl Fn(TimeError) -> TimeError {
    move |e| TimeError::Key { key, error: Box::new(e) }
}

/// Parses the `[time]` table. Errors name the key and the value that was wrong.
pub fn resolve(desc: &TimeDesc) -> Result<DateTime<Utc>, TimeError> {
    match (&desc.local, &desc.tz, &desc.utc) {
        (None, None, Some(utc)) => parse_utc(utc).map_err(key("time.utc")),
        (Some(local), Some(tz), None) => {
            let zone = parse_zone(tz).map_err(key("time.tz"))?;
            let naive = parse_naive(local).map_err(key("time.local"))?;
            local_to_utc(naive, zone).map_err(key("time.local"))
        }
        (Some(_), None, None) => {
            Err(TimeError::Incomplete("time.local needs time.tz (an IANA zone such as \"Asia/Kuala_Lumpur\")"))
        }
        _ => {
            Err(TimeError::Incomplete("[time] needs either `utc = \"YYYY-MM-DDTHH:MM:SSZ\"` or both `local` and `tz`"))
        }
    }
}

pub fn parse_zone(name: &str) -> Result<Tz, TimeError> {
    name.parse::<Tz>().map_err(|_| TimeError::UnknownZone(name.to_string()))
}

pub fn parse_naive(text: &str) -> Result<NaiveDateTime, TimeError> {
    for fmt in ["%Y-%m-%dT%H:%M:%S%.f", "%Y-%m-%dT%H:%M", "%Y-%m-%d %H:%M:%S%.f", "%Y-%m-%d %H:%M"] {
        if let Ok(t) = NaiveDateTime::parse_from_str(text, fmt) {
            return Ok(t);
        }
    }
    Err(TimeError::NotADateTime(text.to_string()))
}

/// Accepts ISO 8601 with `Z` or an offset, and fractional seconds.
pub fn parse_utc(text: &str) -> Result<DateTime<Utc>, TimeError> {
    if let Ok(t) = DateTime::parse_from_rfc3339(text) {
        return Ok(t.with_timezone(&Utc));
    }
    let trimmed = text.strip_suffix('Z').unwrap_or(text);
    parse_naive(trimmed).map(|n| Utc.from_utc_datetime(&n)).map_err(|_| TimeError::NotAnInstant(text.to_string()))
}

/// A wall-clock time that occurs twice (the hour repeated when clocks go back) takes the
/// earlier instant; one that never occurs (skipped by a clock change) is an error.
pub fn local_to_utc(naive: NaiveDateTime, zone: Tz) -> Result<DateTime<Utc>, TimeError> {
    match zone.from_local_datetime(&naive) {
        LocalResult::Single(t) => Ok(t.with_timezone(&Utc)),
        LocalResult::Ambiguous(early, _) => Ok(early.with_timezone(&Utc)),
        LocalResult::None => Err(TimeError::SkippedByClockChange { local: naive, zone }),
    }
}
