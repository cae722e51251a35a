//! `daylit sun`: the sun's position, the day's events and shadow geometry for a place and time;
//! `--batch` for many rows; `daylit sun events --batch` for many place-days.

mod fast_batch;

use std::path::PathBuf;

use chrono::{DateTime, Utc};
use chrono_tz::Tz;

use crate::cli::batch::{self, number, Columns, Get};
use crate::scene::time;
use crate::sun::{self, events, shadow, Algorithm, Atmosphere, Site};

fn finite(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
    if !v.is_finite() {
        return Err(format!("'{s}' is not finite"));
    }
    Ok(v)
}

fn latitude(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
    if !(-90.0..=90.0).contains(&v) {
        return Err(format!("latitude {v} is outside -90..90"));
    }
    Ok(v)
}

fn longitude(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
    if !(-180.0..=180.0).contains(&v) {
        return Err(format!("longitude {v} is outside -180..180"));
    }
    Ok(v)
}

fn positive_height(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
    if !(v > 0.0 && v.is_finite()) {
        return Err(format!("height {v} must be a positive number of metres"));
    }
    Ok(v)
}

#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SunArgs {
    #[command(subcommand)]
    pub events: Option<SunCommand>,
    #[arg(long, allow_negative_numbers = true, value_parser = latitude, required_unless_present = "batch")]
    pub lat: Option<f64>,
    #[arg(long, allow_negative_numbers = true, value_parser = longitude, required_unless_present = "batch")]
    pub lon: Option<f64>,
    /// Local date-time (with --tz) or a UTC instant (ISO 8601).
    #[arg(long, required_unless_present = "batch")]
    pub time: Option<String>,
    /// IANA time zone of --time; without it --time is UTC.
    #[arg(long)]
    pub tz: Option<String>,
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub elevation: f64,
    #[arg(long, default_value_t = 1013.25, allow_negative_numbers = true)]
    pub pressure: f64,
    #[arg(long, default_value_t = 12.0, allow_negative_numbers = true)]
    pub temperature: f64,
    /// TT - UT1 in seconds; estimated from the date when absent.
    #[arg(long, allow_negative_numbers = true)]
    pub delta_t: Option<f64>,
    #[arg(long, value_enum, default_value = "spa")]
    pub algorithm: Algorithm,
    /// Height of a pole, metres: prints its shadow's length and direction.
    #[arg(long, allow_negative_numbers = true, value_parser = positive_height)]
    pub height: Option<f64>,
    /// Azimuth a façade faces, degrees east of north: prints HSA and VSA.
    #[arg(long, allow_negative_numbers = true, value_parser = finite)]
    pub facade: Option<f64>,
    #[arg(long)]
    pub json: bool,
    /// Input CSV: latitude,longitude,elevation_m,timestamp_utc,pressure_hPa,temperature_C,delta_t.
    #[arg(long, requires = "output")]
    pub batch: Option<PathBuf>,
    #[arg(long)]
    pub output: Option<PathBuf>,
    /// Report bad rows and go on instead of stopping at the first.
    #[arg(long)]
    pub keep_going: bool,
    /// With --batch and SPA: every instant through SPA's full time part, instead of the
    /// interpolated series (worst difference 1e-9 deg, see `sun::series`).
    #[arg(long, requires = "batch")]
    pub exact: bool,
}

#[derive(Debug, clap::Subcommand)]
pub enum SunCommand {
    /// Sunrise, transit and sunset for many place-days.
    Events(EventsArgs),
}

#[derive(Debug, clap::Args)]
pub struct EventsArgs {
    /// Input CSV: latitude,longitude,elevation_m,tz,local_date,delta_t.
    #[arg(long)]
    pub batch: PathBuf,
    #[arg(long)]
    pub output: PathBuf,
    #[arg(long)]
    pub keep_going: bool,
}

fn fmt_time(t: Option<DateTime<Utc>>) -> String {
    t.map(|t| t.format("%Y-%m-%dT%H:%M:%S%.3fZ").to_string()).unwrap_or_default()
}

pub fn run(args: SunArgs) -> Result<(), String> {
    if let Some(SunCommand::Events(e)) = args.events {
        return run_events_batch(e);
    }
    if let Some(input) = &args.batch {
        return run_batch(input, args.output.as_ref().unwrap(), args.algorithm, args.keep_going, args.exact);
    }
    let site =
        Site::new(args.lat.unwrap(), args.lon.unwrap(), args.elevation).map_err(|e| format!("--elevation: {e}"))?;
    let text = args.time.as_deref().unwrap();
    let (when, zone): (DateTime<Utc>, Option<Tz>) = match &args.tz {
        Some(tz) => {
            let zone = time::parse_zone(tz).map_err(|e| format!("--tz: {e}"))?;
            let naive = time::parse_naive(text).map_err(|e| format!("--time: {e}"))?;
            (time::local_to_utc(naive, zone).map_err(|e| format!("--time: {e}"))?, Some(zone))
        }
        None => (time::parse_utc(text).map_err(|e| format!("--time: {e}"))?, None),
    };
    let atm = Atmosphere {
        pressure_hpa: args.pressure,
        temperature_c: args.temperature,
        delta_t_s: args.delta_t.unwrap_or_else(|| sun::estimate_delta_t(&when)),
    };
    let p = sun::position(args.algorithm, &site, &when, &atm)?;
    let zone_for_day = zone.unwrap_or(chrono_tz::UTC);
    let date = when.with_timezone(&zone_for_day).date_naive();
    let ev = events::events_on_local_date(&site, zone_for_day, date, atm.delta_t_s)?;
    let local = |t: Option<DateTime<Utc>>| {
        t.map(|t| t.with_timezone(&zone_for_day).format("%Y-%m-%d %H:%M:%S%.3f %Z").to_string())
            .unwrap_or_else(|| "-".into())
    };
    let pole = args.height.map(|h| shadow::pole_shadow(h, &p, 0.0));
    let facade = args.facade.map(|f| shadow::facade_angles(&p, f));
    if args.json {
        let json = serde_json::json!({
            "algorithm": args.algorithm.name(),
            "utc": when.to_rfc3339(),
            "delta_t_s": atm.delta_t_s,
            "zenith_deg": p.zenith_deg,
            "apparent_zenith_deg": p.apparent_zenith_deg,
            "azimuth_deg": p.azimuth_deg,
            "elevation_deg": p.apparent_elevation_deg(),
            "day": {
                "local_date": date.to_string(),
                "status": ev.status.name(),
                "civil_dawn_utc": fmt_time(ev.civil_dawn),
                "sunrise_utc": fmt_time(ev.sunrise),
                "transit_utc": fmt_time(ev.transit),
                "sunset_utc": fmt_time(ev.sunset),
                "civil_dusk_utc": fmt_time(ev.civil_dusk),
            },
            "shadow": pole.map(|s| s.map(|s| serde_json::json!({"length_m": s.length_m, "direction_deg": s.direction_deg}))),
            "facade": facade.map(|f| serde_json::json!({"hsa_deg": f.hsa_deg, "vsa_deg": f.vsa_deg, "in_shade": f.in_shade})),
        });
        println!("{}", serde_json::to_string_pretty(&json).unwrap());
        return Ok(());
    }
    println!(
        "sun ({}) at {:.4}, {:.4} on {} (ΔT {:.1} s)",
        args.algorithm.name(),
        site.latitude,
        site.longitude,
        when.to_rfc3339(),
        atm.delta_t_s
    );
    println!(
        "  zenith {:.6} deg, apparent zenith {:.6} deg, azimuth {:.6} deg, elevation {:.4} deg",
        p.zenith_deg,
        p.apparent_zenith_deg,
        p.azimuth_deg,
        p.apparent_elevation_deg()
    );
    println!(
        "  {} ({}): civil dawn {}, sunrise {}, transit {}, sunset {}, civil dusk {}",
        date,
        ev.status.name(),
        local(ev.civil_dawn),
        local(ev.sunrise),
        local(ev.transit),
        local(ev.sunset),
        local(ev.civil_dusk)
    );
    match pole {
        Some(Some(s)) => println!(
            "  shadow of a {} m pole: {:.3} m towards {:.2} deg",
            args.height.unwrap(),
            s.length_m,
            s.direction_deg
        ),
        Some(None) => {
            println!("  shadow of a {} m pole: none (the sun is not above the horizon)", args.height.unwrap())
        }
        None => {}
    }
    if let Some(f) = facade {
        match f.vsa_deg {
            Some(v) => {
                println!("  façade facing {} deg: HSA {:.3} deg, VSA {:.3} deg", args.facade.unwrap(), f.hsa_deg, v)
            }
            None => {
                println!("  façade facing {} deg: HSA {:.3} deg, in its own shade", args.facade.unwrap(), f.hsa_deg)
            }
        }
    }
    Ok(())
}

/// `sun --batch`: positions.
pub const POSITION_COLUMNS: Columns = Columns {
    required: &["latitude", "longitude", "elevation_m", "timestamp_utc", "pressure_hPa", "temperature_C", "delta_t"],
    added: &["zenith", "apparent_zenith", "azimuth", "elevation"],
};

/// `sun events --batch`: the local day's events.
pub const EVENT_COLUMNS: Columns = Columns {
    required: &["latitude", "longitude", "elevation_m", "tz", "local_date", "delta_t"],
    added: &["status", "sunrise_utc", "transit_utc", "sunset_utc"],
};

/// One row of `sun --batch`.
pub fn position_row(algorithm: Algorithm, get: &Get) -> Result<Vec<String>, String> {
    let site = Site::new(number(get, "latitude")?, number(get, "longitude")?, number(get, "elevation_m")?)?;
    let when = time::parse_utc(&get("timestamp_utc")?).map_err(|e| format!("timestamp_utc: {e}"))?;
    let atm = Atmosphere {
        pressure_hpa: number(get, "pressure_hPa")?,
        temperature_c: number(get, "temperature_C")?,
        delta_t_s: number(get, "delta_t")?,
    };
    let p = sun::position(algorithm, &site, &when, &atm)?;
    Ok(vec![
        p.zenith_deg.to_string(),
        p.apparent_zenith_deg.to_string(),
        p.azimuth_deg.to_string(),
        p.apparent_elevation_deg().to_string(),
    ])
}

/// One row of `sun events --batch`.
pub fn events_row(get: &Get) -> Result<Vec<String>, String> {
    let site = Site::new(number(get, "latitude")?, number(get, "longitude")?, number(get, "elevation_m")?)?;
    let zone = time::parse_zone(&get("tz")?)?;
    let d = get("local_date")?;
    let date =
        chrono::NaiveDate::parse_from_str(&d, "%Y-%m-%d").map_err(|_| format!("local_date '{d}' is not YYYY-MM-DD"))?;
    let e = events::events_on_local_date(&site, zone, date, number(get, "delta_t")?)?;
    Ok(vec![e.status.name().to_string(), fmt_time(e.sunrise), fmt_time(e.transit), fmt_time(e.sunset)])
}

fn run_batch(
    input: &std::path::Path,
    output: &std::path::Path,
    algorithm: Algorithm,
    keep_going: bool,
    exact: bool,
) -> Result<(), String> {
    let fast = match algorithm {
        Algorithm::Spa => fast_batch::run(input, output, keep_going, exact)?,
        _ => None,
    };
    let n = match fast {
        Some(n) => n,
        None => batch::run_files(input, output, &POSITION_COLUMNS, keep_going, |get| position_row(algorithm, get))?,
    };
    eprintln!("wrote {n} rows to {}", output.display());
    Ok(())
}

fn run_events_batch(args: EventsArgs) -> Result<(), String> {
    let n = batch::run_files(&args.batch, &args.output, &EVENT_COLUMNS, args.keep_going, events_row)?;
    eprintln!("wrote {n} rows to {}", args.output.display());
    Ok(())
}
