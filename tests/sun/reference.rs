//! Sun positions and events against NREL SPA values computed by an independent implementation
//! (pvlib 0.16.1; see tests/data/reference/README.md).

#[path = "../common/mod.rs"]
mod common;

use chrono::{DateTime, NaiveDate, Utc};
use daylit::sun::{self, events, Algorithm, Atmosphere, Site};

fn f(rec: &csv::StringRecord, headers: &csv::StringRecord, name: &str) -> f64 {
    let i = headers.iter().position(|h| h == name).unwrap_or_else(|| panic!("column {name}"));
    rec[i].parse().unwrap_or_else(|_| panic!("{name} = {}", &rec[i]))
}

fn s<'a>(rec: &'a csv::StringRecord, headers: &csv::StringRecord, name: &str) -> &'a str {
    let i = headers.iter().position(|h| h == name).unwrap_or_else(|| panic!("column {name}"));
    &rec[i]
}

#[test]
fn spa_matches_reference_within_1e_5_degrees_on_every_row() {
    let mut reader = csv::Reader::from_path(common::reference("sun/spa_positions.csv")).unwrap();
    let h = reader.headers().unwrap().clone();
    let (mut worst_z, mut worst_az, mut worst_app, mut n) = (0f64, 0f64, 0f64, 0);
    for rec in reader.records().map(|r| r.unwrap()) {
        let site = Site::new(f(&rec, &h, "latitude"), f(&rec, &h, "longitude"), f(&rec, &h, "elevation_m")).unwrap();
        let when = daylit::scene::time::parse_utc(s(&rec, &h, "timestamp_utc")).unwrap();
        let atm = Atmosphere {
            pressure_hpa: f(&rec, &h, "pressure_hPa"),
            temperature_c: f(&rec, &h, "temperature_C"),
            delta_t_s: f(&rec, &h, "delta_t"),
        };
        let p = sun::position(Algorithm::Spa, &site, &when, &atm).unwrap();
        let case = s(&rec, &h, "case").to_string();
        assert!(
            p.zenith_deg.is_finite() && p.apparent_zenith_deg.is_finite() && p.azimuth_deg.is_finite(),
            "NaN on {case}"
        );
        let dz = (p.zenith_deg - f(&rec, &h, "zenith")).abs();
        worst_z = worst_z.max(dz);
        assert!(dz <= 1e-5, "{case} {}: zenith off by {dz}", s(&rec, &h, "timestamp_utc"));
        if s(&rec, &h, "near_refraction_switch") != "True" {
            let da = (p.apparent_zenith_deg - f(&rec, &h, "apparent_zenith")).abs();
            worst_app = worst_app.max(da);
            assert!(da <= 1e-5, "{case}: apparent zenith off by {da}");
        }
        if s(&rec, &h, "azimuth_ill_conditioned") != "True" {
            let d = (p.azimuth_deg - f(&rec, &h, "azimuth")).abs();
            let daz = d.min(360.0 - d);
            worst_az = worst_az.max(daz);
            assert!(daz <= 1e-5, "{case} {}: azimuth off by {daz}", s(&rec, &h, "timestamp_utc"));
        }
        n += 1;
    }
    assert!(n > 800, "read {n} rows");
    eprintln!("{n} rows: worst zenith {worst_z:.2e}, apparent {worst_app:.2e}, azimuth {worst_az:.2e} deg");
}

#[test]
fn sun_events_match_the_local_day_root_find_within_2_seconds() {
    let mut reader = csv::Reader::from_path(common::reference("sun/sun_events.csv")).unwrap();
    let h = reader.headers().unwrap().clone();
    let mut checked = 0;
    for rec in reader.records().map(|r| r.unwrap()) {
        if s(&rec, &h, "method") != "spa_rootfind" {
            continue;
        }
        let site = Site::new(f(&rec, &h, "latitude"), f(&rec, &h, "longitude"), f(&rec, &h, "elevation_m")).unwrap();
        let zone = s(&rec, &h, "tz").parse().unwrap();
        let date: NaiveDate = s(&rec, &h, "local_date").parse().unwrap();
        let e = events::events_on_local_date(&site, zone, date, f(&rec, &h, "delta_t")).unwrap();
        assert_eq!(e.status.name(), s(&rec, &h, "status"));
        for (name, got) in [("sunrise_utc", e.sunrise), ("transit_utc", e.transit), ("sunset_utc", e.sunset)] {
            let want = s(&rec, &h, name);
            if want.is_empty() {
                assert!(got.is_none(), "{name} should be absent on {}", s(&rec, &h, "place"));
                continue;
            }
            let want: DateTime<Utc> = daylit::scene::time::parse_utc(want).unwrap();
            let got = got.unwrap_or_else(|| panic!("{name} missing for {}", s(&rec, &h, "place")));
            let dt = (got - want).num_milliseconds().abs() as f64 / 1000.0;
            assert!(dt <= 2.0, "{} {date} {name}: {dt} s off", s(&rec, &h, "place"));
            checked += 1;
        }
    }
    assert!(checked >= 15, "checked {checked} events");
}

#[test]
fn every_algorithm_is_finite_over_a_dense_grid_of_places_years_and_hours() {
    use chrono::TimeZone;
    let atm = Atmosphere::default();
    let mut n = 0;
    for lat in (-90..=90).step_by(15) {
        for lon in (-180..=180).step_by(45) {
            let site = Site::new(lat as f64, lon as f64, 0.0).unwrap();
            for year in (1800..=2200).step_by(50) {
                for hour in 0..24 {
                    let when =
                        Utc.with_ymd_and_hms(year, 3 + (hour % 10) as u32, 1 + hour as u32, hour as u32, 0, 0).unwrap();
                    for alg in Algorithm::ALL {
                        let p = sun::position(alg, &site, &when, &atm).unwrap();
                        assert!(
                            p.zenith_deg.is_finite() && p.apparent_zenith_deg.is_finite() && p.azimuth_deg.is_finite(),
                            "{alg:?} at {lat},{lon} {when}: {p:?}"
                        );
                        assert!(
                            (0.0..=180.0).contains(&p.zenith_deg) && (0.0..360.0).contains(&p.azimuth_deg),
                            "{p:?}"
                        );
                        let d = sun::SunDirection::in_scene(&p, 0.0).0;
                        assert!((d.length() - 1.0).abs() < 1e-5);
                        n += 1;
                    }
                }
            }
        }
    }
    assert!(n > 50_000, "{n}");
}
