//! The command-line contracts of `daylit sun`, `daylit sun events` and `daylit sky`.

#[path = "../common/mod.rs"]
mod common;

use std::process::Command;

fn daylit(args: &[&str]) -> (bool, String, String) {
    let out =
        Command::new(env!("CARGO_BIN_EXE_daylit")).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

fn read(path: &std::path::Path) -> (csv::StringRecord, Vec<csv::StringRecord>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let h = r.headers().unwrap().clone();
    (h, r.records().map(|x| x.unwrap()).collect())
}

fn col(h: &csv::StringRecord, name: &str) -> usize {
    h.iter().position(|c| c == name).unwrap_or_else(|| panic!("column {name} in {h:?}"))
}

#[test]
fn sun_batch_reproduces_the_reference_and_keeps_other_columns() {
    let dir = common::temp_dir("sunbatch");
    let out = dir.join("out.csv");
    let input = common::reference("sun/spa_positions.csv");
    let (ok, _, err) = daylit(&["sun", "--batch", input.to_str().unwrap(), "--output", out.to_str().unwrap()]);
    assert!(ok, "{err}");
    let (h, rows) = read(&out);
    assert!(rows.len() > 800);
    // The input's own columns come first and unchanged (the reference has zenith too, so the
    // added ones are the last four).
    let n = h.len();
    assert_eq!(&h[n - 4], "zenith");
    for r in &rows {
        let want: f64 = r[col(&h, "zenith")].parse().unwrap();
        let got: f64 = r[n - 4].parse().unwrap();
        assert!((want - got).abs() <= 1e-5, "{want} vs {got}");
        assert!(!r[col(&h, "case")].is_empty());
    }
}

#[test]
fn sun_batch_names_the_bad_row_and_keeps_going_when_asked() {
    let dir = common::temp_dir("sunbad");
    let input = dir.join("in.csv");
    std::fs::write(
        &input,
        "latitude,longitude,elevation_m,timestamp_utc,pressure_hPa,temperature_C,delta_t\n\
         1.56,103.64,0,2011-05-14T02:16:00Z,1013.25,20,67\n\
         91,103.64,0,2011-05-14T02:16:00Z,1013.25,20,67\n\
         1.56,103.64,0,2011-05-14T02:17:00.5Z,1013.25,20,67\n",
    )
    .unwrap();
    let out = dir.join("out.csv");
    let (ok, _, err) = daylit(&["sun", "--batch", input.to_str().unwrap(), "--output", out.to_str().unwrap()]);
    assert!(!ok);
    assert!(err.contains("line 3") && err.contains("latitude 91"), "{err}");
    let (ok, _, err) =
        daylit(&["sun", "--batch", input.to_str().unwrap(), "--output", out.to_str().unwrap(), "--keep-going"]);
    assert!(!ok, "a failed row still fails the run");
    assert!(err.contains("1 row(s) failed"), "{err}");
    let (_, rows) = read(&out);
    assert_eq!(rows.len(), 3, "good rows are written, the bad one with empty results");
    assert!(rows[1][7].is_empty() && !rows[2][7].is_empty());
}

#[test]
fn events_batch_matches_the_root_find_reference() {
    let dir = common::temp_dir("events");
    let out = dir.join("out.csv");
    let input = common::reference("sun/sun_events.csv");
    let (ok, _, err) =
        daylit(&["sun", "events", "--batch", input.to_str().unwrap(), "--output", out.to_str().unwrap()]);
    assert!(ok, "{err}");
    let (h, rows) = read(&out);
    let n = h.len();
    let mut checked = 0;
    for r in rows.iter().filter(|r| &r[col(&h, "method")] == "spa_rootfind") {
        assert_eq!(&r[n - 4], &r[col(&h, "status")]);
        for k in 0..3 {
            let want = &r[col(&h, ["sunrise_utc", "transit_utc", "sunset_utc"][k])];
            let got = &r[n - 3 + k];
            let (w, g) = (daylit::scene::time::parse_utc(want).unwrap(), daylit::scene::time::parse_utc(got).unwrap());
            assert!((w - g).num_milliseconds().abs() <= 2000, "{want} vs {got}");
            checked += 1;
        }
    }
    assert!(checked >= 15);
}

#[test]
fn sky_batch_reproduces_preetham_reference_values() {
    let dir = common::temp_dir("skybatch");
    let input = common::reference("sky/preetham.csv");
    for (model, variant) in [("preetham", "paper"), ("preetham-reference-code", "utah")] {
        let out = dir.join(format!("{model}.csv"));
        let (ok, _, err) =
            daylit(&["sky", "--batch", input.to_str().unwrap(), "--output", out.to_str().unwrap(), "--model", model]);
        assert!(ok, "{err}");
        let (h, rows) = read(&out);
        let n = h.len();
        assert_eq!(&h[n - 1], "flags");
        let mut compared = 0;
        for r in rows.iter().filter(|r| &r[col(&h, "variant")] == variant && r[col(&h, "flags")].is_empty()) {
            assert!(r[n - 1].is_empty(), "no flags where the reference has none");
            for (k, name) in
                ["x", "y", "Y_kcd_m2", "X", "Y_XYZ", "Z", "lin_sRGB_R", "lin_sRGB_G", "lin_sRGB_B"].iter().enumerate()
            {
                let want: f64 = r[col(&h, name)].parse().unwrap();
                let got: f64 = r[n - 10 + k].parse().unwrap();
                assert!((want - got).abs() <= 1e-6 * want.abs().max(1e-9), "{model} {name}: {want} vs {got}");
            }
            compared += 1;
        }
        assert!(compared > 500);
    }
}

#[test]
fn sky_batch_hosek_matches_mitsuba_with_its_unit_factor() {
    let dir = common::temp_dir("hosekbatch");
    let (_, rows) = read(&common::reference("sky/hosek_mitsuba_rgb.csv"));
    let input = dir.join("in.csv");
    let mut text = String::from("turbidity,theta_sun_deg,theta_view_deg,dphi_deg,albedo\n");
    for r in &rows {
        let e: f64 = r[2].parse().unwrap();
        text.push_str(&format!("{},{},{},{},{}\n", &r[0], 90.0 - e, &r[3], &r[4], &r[1]));
    }
    std::fs::write(&input, text).unwrap();
    let out = dir.join("out.csv");
    let (ok, _, err) =
        daylit(&["sky", "--batch", input.to_str().unwrap(), "--output", out.to_str().unwrap(), "--model", "hosek"]);
    assert!(ok, "{err}");
    let (h, got) = read(&out);
    let rgb = [col(&h, "lin_sRGB_R"), col(&h, "lin_sRGB_G"), col(&h, "lin_sRGB_B")];
    for (want, got) in rows.iter().zip(&got) {
        let w: Vec<f64> = (5..8).map(|k| want[k].parse().unwrap()).collect();
        let g: Vec<f64> = rgb.iter().map(|&k| got[k].parse::<f64>().unwrap() * 0.009367658735689113).collect();
        let scale = w.iter().fold(0f64, |m, v| m.max(v.abs()));
        for k in 0..3 {
            assert!((w[k] - g[k]).abs() <= 2e-4 * scale, "{w:?} vs {g:?}");
        }
    }
}

#[test]
fn sun_command_prints_position_events_and_shadow_geometry() {
    let (ok, out, err) = daylit(&[
        "sun",
        "--lat",
        "1.56",
        "--lon",
        "103.64",
        "--time",
        "2011-05-14T10:16:00",
        "--tz",
        "Asia/Kuala_Lumpur",
        "--height",
        "2",
        "--facade",
        "90",
        "--json",
    ]);
    assert!(ok, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    let el = j["elevation_deg"].as_f64().unwrap();
    assert!((el - 46.0).abs() < 0.05, "{el}");
    assert_eq!(j["day"]["status"], "normal");
    let len = j["shadow"]["length_m"].as_f64().unwrap();
    assert!((len - 2.0 / el.to_radians().tan()).abs() < 1e-9);
    assert!(j["facade"]["vsa_deg"].as_f64().is_some());
    let (ok, _, err) = daylit(&["sun", "--lat", "91", "--lon", "0", "--time", "2011-05-14T10:16:00Z"]);
    assert!(!ok && err.contains("latitude 91 is outside -90..90"), "{err}");
    let (ok, _, err) =
        daylit(&["sun", "--lat", "1", "--lon", "0", "--time", "2011-05-14T10:16:00", "--tz", "Mars/Base"]);
    assert!(!ok && err.contains("unknown time zone 'Mars/Base'"), "{err}");
}

fn write_input(dir: &std::path::Path, name: &str, bytes: &[u8]) -> String {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p.to_str().unwrap().to_string()
}

const SUN_HEADER: &str = "latitude,longitude,elevation_m,timestamp_utc,pressure_hPa,temperature_C,delta_t\n";

#[test]
fn wrong_columns_and_non_numbers_are_named_with_file_and_line() {
    let dir = common::temp_dir("csvbad");
    let out = dir.join("out.csv");
    let out = out.to_str().unwrap();
    let input = write_input(&dir, "cols.csv", b"lat,lon,when\n1,2,3\n");
    let (ok, _, err) = daylit(&["sun", "--batch", &input, "--output", out]);
    assert!(!ok && err.contains("cols.csv") && err.contains("missing column(s) latitude, longitude"), "{err}");
    let input =
        write_input(&dir, "nan.csv", format!("{SUN_HEADER}1.5,103,0,2011-05-14T02:16:00Z,abc,20,67\n").as_bytes());
    let (ok, _, err) = daylit(&["sun", "--batch", &input, "--output", out]);
    assert!(!ok && err.contains("nan.csv line 2") && err.contains("pressure_hPa 'abc' is not a number"), "{err}");
    let input =
        write_input(&dir, "inf.csv", format!("{SUN_HEADER}1.5,103,0,2011-05-14T02:16:00Z,1000,inf,67\n").as_bytes());
    let (ok, _, err) = daylit(&["sun", "--batch", &input, "--output", out]);
    assert!(!ok && err.contains("temperature_C 'inf' is not finite"), "{err}");
    let input = write_input(&dir, "short.csv", format!("{SUN_HEADER}1.5,103,0\n").as_bytes());
    let (ok, _, err) = daylit(&["sun", "--batch", &input, "--output", out]);
    assert!(!ok && err.contains("short.csv line 2") && err.contains("column timestamp_utc is missing"), "{err}");
    let mut bad_utf8 = SUN_HEADER.as_bytes().to_vec();
    bad_utf8.extend(b"1.5,103,0,\xff\xfe,1000,20,67\n");
    let input = write_input(&dir, "utf8.csv", &bad_utf8);
    let (ok, _, err) = daylit(&["sun", "--batch", &input, "--output", out]);
    assert!(!ok && err.contains("utf8.csv line 2") && err.contains("UTF-8"), "{err}");
    let input = write_input(&dir, "empty.csv", b"");
    let (ok, _, err) = daylit(&["sky", "--batch", &input, "--output", out, "--model", "hosek"]);
    assert!(!ok && err.contains("empty.csv") && err.contains("missing column(s) turbidity"), "{err}");
    let input = write_input(
        &dir,
        "date.csv",
        b"latitude,longitude,elevation_m,tz,local_date,delta_t\n1,2,0,UTC,2011-02-30,67\n",
    );
    let (ok, _, err) = daylit(&["sun", "events", "--batch", &input, "--output", out]);
    assert!(!ok && err.contains("date.csv line 2") && err.contains("local_date '2011-02-30'"), "{err}");
}

#[test]
fn a_stopped_batch_leaves_the_previous_output_untouched() {
    let dir = common::temp_dir("csvatomic");
    let out = dir.join("out.csv");
    std::fs::write(&out, "previous results\n").unwrap();
    let input = write_input(
        &dir,
        "in.csv",
        format!("{SUN_HEADER}1.5,103,0,2011-05-14T02:16:00Z,1013,20,67\n91,0,0,2011-05-14T02:16:00Z,1013,20,67\n")
            .as_bytes(),
    );
    let (ok, _, _) = daylit(&["sun", "--batch", &input, "--output", out.to_str().unwrap()]);
    assert!(!ok);
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "previous results\n");
    let leftovers = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().contains(".partial-"))
        .count();
    assert_eq!(leftovers, 0, "no temporary file is left behind");
}

#[test]
fn a_large_batch_streams_through_without_error() {
    // 100k rows (about 8 MB) in and out: rows are read and written one at a time.
    let dir = common::temp_dir("csvlarge");
    let mut text = String::from(SUN_HEADER);
    for i in 0..100_000 {
        text.push_str(&format!(
            "{},{},0,2011-05-14T02:{:02}:{:02}Z,1013.25,20,67\n",
            (i % 170) as f64 - 85.0,
            (i % 350) as f64 - 175.0,
            (i / 60) % 60,
            i % 60
        ));
    }
    let input = write_input(&dir, "large.csv", text.as_bytes());
    let out = dir.join("out.csv");
    let (ok, _, err) = daylit(&["sun", "--batch", &input, "--output", out.to_str().unwrap(), "--algorithm", "psa"]);
    assert!(ok, "{err}");
    let (_, rows) = read(&out);
    assert_eq!(rows.len(), 100_000);
    assert!(rows.iter().all(|r| r[7].parse::<f64>().is_ok_and(f64::is_finite)));
}

#[test]
fn a_time_series_is_interpolated_within_1e_6_deg_and_exact_reproduces_spa() {
    // Two days a minute apart at two sites, with a bad row and a second ΔT among them: the
    // series covers most rows, the odd ones take SPA per instant.
    let dir = common::temp_dir("sunseries");
    let mut text = String::from(SUN_HEADER);
    for i in 0..2880 {
        let (lat, lon) = if i % 500 < 250 { (39.74, -105.18) } else { (-33.9, 18.4) };
        let delta_t = if i == 1000 { 68.5 } else { 69.0 };
        text.push_str(&format!(
            "{lat},{lon},1830,2024-06-{:02}T{:02}:{:02}:00Z,830,12,{delta_t}\n",
            20 + i / 1440,
            (i / 60) % 24,
            i % 60
        ));
        if i == 2000 {
            text.push_str("39.74,-105.18,1830,2024-06-21T99:00:00Z,830,12,69\n");
        }
    }
    let input = write_input(&dir, "series.csv", text.as_bytes());
    let (series, exact) = (dir.join("series_out.csv"), dir.join("exact_out.csv"));
    for (out, flag) in [(&series, None), (&exact, Some("--exact"))] {
        let mut args = vec!["sun", "--batch", &input, "--output", out.to_str().unwrap(), "--keep-going"];
        args.extend(flag);
        let (ok, _, err) = daylit(&args);
        assert!(!ok && err.contains("series.csv line 2003") && err.contains("1 row(s) failed"), "{err}");
    }
    let ((h, a), (_, b)) = (read(&series), read(&exact));
    assert_eq!(a.len(), 2881);
    let mut worst = 0f64;
    for (x, y) in a.iter().zip(&b) {
        if y[col(&h, "zenith")].is_empty() {
            assert!(x[col(&h, "zenith")].is_empty(), "the bad row has no results on either path");
            continue;
        }
        // --exact is SPA per instant, as `daylit sun` computes one.
        let site = daylit::sun::Site::new(y[0].parse().unwrap(), y[1].parse().unwrap(), 1830.0).unwrap();
        let when = daylit::scene::time::parse_utc(&y[3]).unwrap();
        let atm =
            daylit::sun::Atmosphere { pressure_hpa: 830.0, temperature_c: 12.0, delta_t_s: y[6].parse().unwrap() };
        let p = daylit::sun::spa::position(&site, &when, &atm).unwrap();
        assert_eq!(y[col(&h, "zenith")].parse::<f64>().unwrap(), p.zenith_deg);
        assert_eq!(y[col(&h, "azimuth")].parse::<f64>().unwrap(), p.azimuth_deg);
        for c in ["zenith", "apparent_zenith", "azimuth", "elevation"] {
            let (s, e): (f64, f64) = (x[col(&h, c)].parse().unwrap(), y[col(&h, c)].parse().unwrap());
            worst = worst.max((s - e).abs());
        }
    }
    eprintln!("interpolated against exact: worst {worst:.2e} deg");
    assert!(worst < 1e-6 && worst > 0.0, "{worst}");
}

#[test]
fn the_fast_sun_reader_agrees_with_the_general_one_across_pieces() {
    // Over 200 KB (several of the fast reader's 64 KB pieces) with CRLF line ends, blank and
    // white-space lines, padded fields and a bad row deep in. The same rows with one quoted
    // field go through the general CSV reader: both give the same results and line numbers.
    let dir = common::temp_dir("sunfastgeneral");
    let mut rows = Vec::new();
    for i in 0..4000 {
        let padded = if i % 7 == 0 { " 39.74 " } else { "39.74" };
        rows.push(format!(
            "{padded},-105.18,1830,2024-03-{:02}T{:02}:{:02}:30Z,830,12,69\r\n",
            1 + i / 1440,
            (i / 60) % 24,
            i % 60
        ));
        if i % 400 == 0 {
            rows.push("\r\n   \r\n".into());
        }
        if i == 2500 {
            rows.push("39.74,-105.18,1830,2024-03-02T10:61:00Z,830,12,69\r\n".into());
        }
        if i == 1200 {
            // A line longer than a piece (a latitude written with 100,000 leading zeros).
            rows.push(format!("{}39.74,-105.18,1830,2024-03-01T20:00:30Z,830,12,69\r\n", "0".repeat(100_000)));
        }
    }
    let body = rows.concat();
    let fast = write_input(&dir, "fast.csv", format!("{SUN_HEADER}{body}").as_bytes());
    let general = write_input(
        &dir,
        "general.csv",
        format!("{SUN_HEADER}{body}\"39.74\",-105.18,1830,2024-03-04T00:00:00Z,830,12,69\n").as_bytes(),
    );
    assert!(std::fs::metadata(&fast).unwrap().len() > 200_000);
    let mut results = Vec::new();
    for (input, flag) in [(&fast, Some("--exact")), (&general, Some("--exact")), (&fast, None)] {
        let out = dir.join(format!("out{}.csv", results.len()));
        let mut args = vec!["sun", "--batch", input, "--output", out.to_str().unwrap(), "--keep-going"];
        args.extend(flag);
        let (ok, _, err) = daylit(&args);
        assert!(!ok && err.contains("1 row(s) failed"), "{err}");
        let line = err.lines().find(|l| l.contains(" line ")).unwrap_or_default().to_string();
        assert!(line.contains("timestamp_utc"), "{line}");
        results.push((line.split(" line ").nth(1).map(|s| s.split(':').next().unwrap_or("").to_string()), read(&out)));
    }
    let expected_line = 2 + body[..body.find("10:61").unwrap()].matches('\n').count();
    for (line, _) in &results {
        assert_eq!(line.as_deref(), Some(expected_line.to_string().as_str()), "the bad row's line number");
    }
    let ((h, a), (_, b), (_, c)) = (&results[0].1, &results[1].1, &results[2].1);
    assert_eq!(a.len(), 4002);
    assert_eq!(b.len(), a.len() + 1, "the general reader's file has one more row");
    for ((x, y), z) in a.iter().zip(b).zip(c) {
        for name in ["zenith", "apparent_zenith", "azimuth", "elevation"] {
            let k = col(h, name);
            assert_eq!(x[k], y[k], "--exact on the fast and general readers: {name}");
            if !x[k].is_empty() {
                let (e, s): (f64, f64) = (x[k].parse().unwrap(), z[k].parse().unwrap());
                assert!((e - s).abs() < 1e-6, "interpolated {name}: {s} against {e}");
            }
        }
    }
}
