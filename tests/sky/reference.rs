//! Sky models against independent implementations (tests/data/reference/sky), and a dense sweep
//! of what the renderer uses.

#[path = "../common/mod.rs"]
mod common;

use daylit::sky::hosek::HosekSky;
use daylit::sky::model::{Sky, SkyModel, SkySettings};
use daylit::sky::preetham::{gamma, CoefficientSet, PreethamSky};
use daylit::sun::SunPosition;
use glam::DVec3;

fn column(h: &csv::StringRecord, name: &str) -> usize {
    h.iter().position(|c| c == name).unwrap_or_else(|| panic!("column {name}"))
}

#[test]
fn preetham_matches_reference_for_both_coefficient_sets() {
    let mut reader = csv::Reader::from_path(common::reference("sky/preetham.csv")).unwrap();
    let h = reader.headers().unwrap().clone();
    let get = |r: &csv::StringRecord, n: &str| -> f64 { r[column(&h, n)].parse().unwrap() };
    let mut compared = [0usize; 2];
    let mut flags_checked = 0;
    for r in reader.records().map(|r| r.unwrap()) {
        let set = match &r[column(&h, "variant")] {
            "paper" => CoefficientSet::Paper,
            "utah" => CoefficientSet::ReferenceCode,
            other => panic!("variant {other}"),
        };
        let (t, ts, tv, dp) = (
            get(&r, "turbidity"),
            get(&r, "theta_sun_deg").to_radians(),
            get(&r, "theta_view_deg").to_radians(),
            get(&r, "dphi_deg").to_radians(),
        );
        let sky = PreethamSky::new(t, ts, set);
        let s = sky.evaluate(tv, gamma(tv, ts, dp));
        // The flags are part of the contract: same problems named on every row.
        let mut want: Vec<&str> = r[column(&h, "flags")].split('|').filter(|f| !f.is_empty()).collect();
        let mut got = sky.flags(tv, &s);
        want.sort();
        got.sort();
        assert_eq!(
            got,
            want,
            "flags for T={t} θs={} θ={} Δφ={}",
            get(&r, "theta_sun_deg"),
            get(&r, "theta_view_deg"),
            get(&r, "dphi_deg")
        );
        flags_checked += 1;
        if !r[column(&h, "flags")].is_empty() {
            continue;
        }
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-12);
        for (name, value) in [
            ("Yz_kcd_m2", sky.zenith_y),
            ("xz", sky.zenith_x),
            ("yz", sky.zenith_yc),
            ("x", s.x),
            ("y", s.y),
            ("Y_kcd_m2", s.luminance),
            ("X", s.xyz.x),
            ("Z", s.xyz.z),
            ("lin_sRGB_R", s.rgb.x),
            ("lin_sRGB_G", s.rgb.y),
            ("lin_sRGB_B", s.rgb.z),
        ] {
            let want = get(&r, name);
            // 1e-6 relative; the reference prints 12 significant digits.
            assert!(rel(value, want) <= 1e-6, "{set:?} T={t} {name}: {value} vs {want}");
        }
        compared[(set == CoefficientSet::ReferenceCode) as usize] += 1;
    }
    assert!(compared[0] > 500 && compared[1] > 500, "compared {compared:?}");
    assert!(flags_checked > 2000);
}

#[test]
fn hosek_matches_mitsuba_within_2e_4_of_the_largest_channel() {
    // Mitsuba multiplies its RGB by 1/106.7502594 (see the hosek README).
    const MITSUBA: f64 = 0.009367658735689113;
    let mut reader = csv::Reader::from_path(common::reference("sky/hosek_mitsuba_rgb.csv")).unwrap();
    let h = reader.headers().unwrap().clone();
    let mut worst = 0f64;
    let mut n = 0;
    for r in reader.records().map(|r| r.unwrap()) {
        let get = |name: &str| -> f64 { r[column(&h, name)].parse().unwrap() };
        let e = get("sun_elevation_deg").to_radians();
        let (theta, dphi) = (get("theta_view_deg").to_radians(), get("dphi_deg").to_radians());
        let a = get("albedo");
        let sky = HosekSky::new(get("turbidity"), [a, a, a], e);
        let cos_gamma = (e.sin() * theta.cos() + e.cos() * theta.sin() * dphi.cos()).clamp(-1.0, 1.0);
        let rgb = sky.radiance(theta, cos_gamma.acos()) * MITSUBA;
        let want = DVec3::new(get("R"), get("G"), get("B"));
        let scale = want.abs().max_element();
        let err = (rgb - want).abs().max_element() / scale;
        worst = worst.max(err);
        assert!(err <= 2e-4, "row {n}: {rgb} vs {want} ({err:.2e} of max)");
        n += 1;
    }
    assert_eq!(n, 1000);
    eprintln!("hosek vs mitsuba: worst {worst:.2e} of the row's largest channel");
}

#[test]
fn renderer_sky_is_finite_and_non_negative_over_a_dense_sweep() {
    let mut checked = 0usize;
    for model in [SkyModel::Preetham, SkyModel::PreethamReferenceCode, SkyModel::Hosek] {
        for t in [1.0, 1.5, 2.0, 3.0, 5.0, 8.0, 10.0, 12.0] {
            for sun_zenith in (0..=100).step_by(4).map(|z| z as f64).chain([89.9, 90.0, 90.1]) {
                let sun = SunPosition::from_elevation_azimuth(90.0 - sun_zenith, 135.0);
                let sky = Sky::new(SkySettings { model, turbidity: t, ground_albedo: 0.3, constant: DVec3::ONE }, &sun);
                let e = sky.sun_irradiance();
                assert!(e.is_finite() && e.min_element() >= 0.0, "{model:?} T={t} sun zenith {sun_zenith}: {e}");
                for view_zenith in (0..=100).step_by(5).map(|z| z as f64).chain([89.5, 89.9, 90.0]) {
                    for dphi in (0..360).step_by(30) {
                        let v = daylit::sun::enu(90.0 - view_zenith, 135.0 + dphi as f64);
                        let l = sky.radiance(v) + sky.sun_disc(v);
                        assert!(
                            l.is_finite() && l.min_element() >= 0.0,
                            "{model:?} T={t} sun {sun_zenith} view {view_zenith} dphi {dphi}: {l}"
                        );
                        checked += 1;
                    }
                }
            }
        }
    }
    assert!(checked > 100_000, "{checked}");
}

#[test]
fn renderer_sky_is_continuous_as_the_sun_sets() {
    for model in [SkyModel::Preetham, SkyModel::Hosek] {
        let settings = SkySettings { model, turbidity: 3.0, ground_albedo: 0.3, constant: DVec3::ONE };
        let at = |e: f64| {
            Sky::new(settings, &SunPosition::from_elevation_azimuth(e, 270.0)).radiance(daylit::sun::enu(20.0, 250.0))
        };
        let below = at(-1e-9);
        // Hosek warps elevation by a cube root, so its approach to the horizon is steep but
        // continuous: the jump across the horizon must shrink with the step.
        let jump = |e: f64| (at(e) - below).abs().max_element() / below.max_element();
        let (j3, j6, j9) = (jump(1e-3), jump(1e-6), jump(1e-9));
        assert!(j9 < j6 && j6 < j3 && j9 < 5e-3, "{model:?}: jumps {j3:.2e} {j6:.2e} {j9:.2e}");
        assert!(at(-7.0).max_element() < 1e-5, "{model:?} at -7°: night floor only");
        let fade = (at(-3.0) / at(-1e-9)).max_element();
        assert!(fade > 0.2 && fade < 0.3, "{model:?}: at -3° the fade is 0.25, got {fade}");
    }
}
