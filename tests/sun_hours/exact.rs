//! Sun-hours studies on the CPU twin against independent counts: probes on the default scene
//! against a brute-force count at 1-second steps, a receiver nothing shades against SPA's
//! apparent centre above the horizon second by second, and the hard cases (polar day and
//! night, the sun through the zenith at the equator, surfaces facing away all day).

#[path = "../common/mod.rs"]
mod common;

use daylit::renderer::sky_light::twin::sky_geometry;
use daylit::renderer::sun_hours::twin::plan::{PlanOverrides, StudyPlan};
use daylit::renderer::sun_hours::twin::receivers::{ground_map, StudyReceivers, Wanted};
use daylit::renderer::sun_hours::twin::study::{self, Exposure, StudyStats};
use daylit::renderer::sun_hours::twin::CpuSunVisibility;
use daylit::scene::sun_hours_settings::ProbeDesc;
use daylit::scene::Scene;
use daylit::sun::{self, Algorithm};

const PROBES_ONLY: Wanted = Wanted { elements: false, ground: false, pixels: false };

/// The default scene's file with `[site]` and `[time]` replaced (its models found beside it).
fn scene_at(site_and_time: Option<&str>) -> Scene {
    let path = common::repo_path("assets/scenes/default.toml");
    let mut text = std::fs::read_to_string(&path).unwrap();
    if let Some(replacement) = site_and_time {
        let start = text.find("[site]").unwrap();
        let end = text.find("[sun]").unwrap();
        text.replace_range(start..end, replacement);
    }
    let mut scene = Scene::from_toml(&path, &text).unwrap();
    scene.set_output_size(32, 18);
    scene
}

fn probe(name: &str, position: [f64; 3], normal: [f64; 3]) -> ProbeDesc {
    ProbeDesc { name: name.into(), position, normal: Some(normal) }
}

/// The probes' exposure over [from, to] at `step`, refined to `refine` seconds.
fn study(
    scene: &Scene,
    probes: &[ProbeDesc],
    from: &str,
    to: &str,
    step: &str,
    refine: f64,
) -> (Vec<Exposure>, StudyStats) {
    let o = PlanOverrides {
        from: Some(from.into()),
        to: Some(to.into()),
        step: Some(step.into()),
        refine: Some(refine),
        shadows: None,
    };
    let plan = StudyPlan::new(scene, &o).unwrap();
    let receivers = StudyReceivers::build(scene, probes, ground_map(scene, &plan.desc.ground, &[]), PROBES_ONLY);
    let sky = sky_geometry(scene);
    let mut vis = CpuSunVisibility { bvh: &sky.bvh, receivers: &receivers.receivers };
    match study::run(&plan.interval, &plan.clock().unwrap(), &mut vis, &mut |_, _| {}) {
        Ok(out) => out,
        Err(never) => match never {},
    }
}

/// Seconds with SPA's apparent centre above the horizon, counted at each second's middle.
fn spa_seconds_above(scene: &Scene, from: &str, to: &str) -> f64 {
    let plan =
        StudyPlan::new(scene, &PlanOverrides { from: Some(from.into()), to: Some(to.into()), ..Default::default() })
            .unwrap();
    let (a, b) = (plan.interval.from_s, plan.interval.to_s);
    let n = (b - a).round() as i64;
    use rayon::prelude::*;
    (0..n)
        .into_par_iter()
        .filter(|k| {
            let t = daylit::renderer::sun_hours::twin::clock::instant(a + *k as f64 + 0.5);
            let p = sun::position(Algorithm::Spa, &plan.site, &t, &plan.atmosphere).unwrap();
            p.apparent_elevation_deg() > 0.0
        })
        .count() as f64
}

#[test]
fn probes_on_the_default_scene_match_a_one_second_count_within_a_minute() {
    let scene = scene_at(None);
    // Around the building (x -6..6, z -4..6, 11 m high), the pole (at x 9, z 6, 6 m high) and
    // the torus (at x -7.5, z 8), and open ground.
    let probes = [
        probe("west-of-building", [-9.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        probe("east-of-building", [8.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        probe("building-east-wall", [6.0, 2.0, 1.0], [1.0, 0.0, 0.0]),
        probe("west-of-pole", [7.0, 0.0, 6.0], [0.0, 1.0, 0.0]),
        probe("torus-hole", [-7.5, 0.0, 8.0], [0.0, 1.0, 0.0]),
        probe("beside-torus", [-4.0, 0.0, 8.5], [0.0, 1.0, 0.0]),
        probe("open", [60.0, 0.0, 60.0], [0.0, 1.0, 0.0]),
    ];
    let (day, end) = ("2011-03-21", "2011-03-21");
    let (fast, stats) = study(&scene, &probes, day, end, "10min", 1.0);
    let (brute, _) = study(&scene, &probes, day, end, "1s", 0.0);
    let (coarse, _) = study(&scene, &probes, day, end, "10min", 0.0);
    let mut shaded = 0;
    for (k, p) in probes.iter().enumerate() {
        let (f, b, c) = (fast[k], brute[k], coarse[k]);
        let err = (f.seconds - b.seconds).abs();
        eprintln!(
            "{:20} 10 min refined {:9.1} s, 1 s count {:9.1} s (|diff| {err:.2} s, {} crossings, {} at 1 s); unrefined {:+.1} s",
            p.name,
            f.seconds,
            b.seconds,
            f.crossings,
            b.crossings,
            c.seconds - b.seconds
        );
        assert!(err <= 60.0, "{}: {err} s from the 1-second count", p.name);
        // What the refinement promises where both found the same crossings: half a second per
        // crossing, the count's own half a second too. (A shadow that comes and goes within
        // one step is missed by the study: its seconds are the difference.)
        if f.crossings == b.crossings {
            assert!(
                err <= 1.0 * f.crossings.max(1) as f64 + 1e-6,
                "{}: {err} s over {} crossings",
                p.name,
                f.crossings
            );
            let apart = |a: Option<f64>, b: Option<f64>| match (a, b) {
                (Some(a), Some(b)) => (a - b).abs(),
                (None, None) => 0.0,
                _ => f64::INFINITY,
            };
            let (first, last) = (apart(f.first_s, b.first_s), apart(f.last_s, b.last_s));
            assert!(first <= 1.0 && last <= 1.0, "{}: first {first} s, last {last} s apart", p.name);
        }
        // Shaded for at least ten minutes of the day.
        shaded += (b.seconds < brute[probes.len() - 1].seconds - 600.0) as usize;
    }
    assert!(shaded >= 3, "the probes must include shaded ones: {shaded}");
    assert!(stats.refinement_queries > 0);
}

#[test]
fn a_receiver_nothing_shades_sees_the_sun_while_its_apparent_centre_is_up() {
    let scene = scene_at(None);
    let probes = [probe("open", [80.0, 0.0, -80.0], [0.0, 1.0, 0.0])];
    let (day, end) = ("2011-03-21", "2011-03-21");
    let (e, _) = study(&scene, &probes, day, end, "10min", 1.0);
    let spa = spa_seconds_above(&scene, day, end);
    let diff = (e[0].seconds - spa).abs();
    eprintln!("open ground: {:.1} s of sun, SPA's centre up {spa:.0} s (diff {diff:.2} s)", e[0].seconds);
    assert!(diff <= 2.0, "{diff} s");
    // The upper limb (sunrise and sunset of `sun events`) is up about two minutes longer.
    let plan = StudyPlan::new(&scene, &PlanOverrides::default()).unwrap();
    let zone = plan.zone.unwrap();
    let date = chrono::NaiveDate::from_ymd_opt(2011, 3, 21).unwrap();
    let ev = sun::events::events_on_local_date(&plan.site, zone, date, plan.atmosphere.delta_t_s).unwrap();
    let limb = (ev.sunset.unwrap() - ev.sunrise.unwrap()).num_milliseconds() as f64 / 1000.0;
    let longer = limb - e[0].seconds;
    eprintln!("sunrise to sunset (upper limb): {limb:.0} s, {longer:.0} s longer");
    assert!((60.0..240.0).contains(&longer), "{longer} s");
}

fn polar(date: &str) -> Scene {
    let _ = date;
    scene_at(Some(
        "[site]\nlatitude = 78.0\nlongitude = 15.6\nelevation_m = 0.0\n\n[time]\nlocal = \"2026-06-21T12:00:00\"\n\
         tz = \"Arctic/Longyearbyen\"\n\n",
    ))
}

#[test]
fn polar_day_and_polar_night_are_all_sun_and_none() {
    let scene = polar("june");
    let probes =
        [probe("open", [80.0, 0.0, -80.0], [0.0, 1.0, 0.0]), probe("down", [80.0, 1.0, -80.0], [0.0, -1.0, 0.0])];
    let (june, _) = study(&scene, &probes, "2026-06-21", "2026-06-21", "10min", 1.0);
    assert!((june[0].seconds - 86_400.0).abs() < 1e-6, "polar day: {} s", june[0].seconds);
    assert_eq!(june[0].crossings, 0);
    let (december, stats) = study(&scene, &probes, "2026-12-21", "2026-12-21", "10min", 1.0);
    assert_eq!(december[0], Exposure::default(), "polar night");
    assert_eq!(stats.above_horizon, 0);
    for e in june.iter().chain(&december) {
        assert!(e.seconds.is_finite() && e.seconds >= 0.0);
    }
    // Facing the ground all day: never.
    assert_eq!(june[1], Exposure::default());
}

#[test]
fn at_the_equator_on_the_equinox_east_and_west_walls_share_the_day() {
    let scene = scene_at(Some(
        "[site]\nlatitude = 0.0\nlongitude = 0.0\nelevation_m = 0.0\n\n[time]\nutc = \"2026-03-20T12:00:00Z\"\n\n",
    ));
    let probes = [
        probe("up", [80.0, 0.0, -80.0], [0.0, 1.0, 0.0]),
        probe("east", [80.0, 1.0, -80.0], [1.0, 0.0, 0.0]),
        probe("west", [80.0, 1.0, -80.0], [-1.0, 0.0, 0.0]),
        probe("down", [80.0, 1.0, -80.0], [0.0, -1.0, 0.0]),
    ];
    let (day, end) = ("2026-03-20", "2026-03-20");
    let (e, _) = study(&scene, &probes, day, end, "10min", 1.0);
    let spa = spa_seconds_above(&scene, day, end);
    eprintln!("up {:.1} s, east {:.1} s, west {:.1} s, SPA {spa:.0} s", e[0].seconds, e[1].seconds, e[2].seconds);
    assert!((e[0].seconds - spa).abs() <= 2.0);
    // The sun crosses the meridian (within 0.1° of the zenith) at noon: every moment it is up,
    // it is east or west of a vertical wall's plane.
    assert!((e[1].seconds + e[2].seconds - e[0].seconds).abs() <= 4.0);
    assert!((e[1].seconds - e[2].seconds).abs() < 600.0, "the morning and the afternoon are about equal");
    assert_eq!(e[3], Exposure::default());
}

#[test]
fn irradiation_integrates_the_models_light_over_the_sunlit_time() {
    use daylit::renderer::sun_hours::twin::light::{normal_enu, sample_light};
    use daylit::renderer::sun_hours::twin::study::Irradiation;
    let scene = scene_at(None);
    let probes = [
        probe("open", [80.0, 0.0, -80.0], [0.0, 1.0, 0.0]),
        probe("east-of-building", [8.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        probe("down", [80.0, 1.0, -80.0], [0.0, -1.0, 0.0]),
    ];
    let o = PlanOverrides {
        from: Some("2011-03-21".into()),
        to: Some("2011-03-21".into()),
        step: Some("10min".into()),
        refine: Some(1.0),
        shadows: None,
    };
    let plan = StudyPlan::new(&scene, &o).unwrap();
    let receivers = StudyReceivers::build(&scene, &probes, ground_map(&scene, &plan.desc.ground, &[]), PROBES_ONLY);
    let sky = sky_geometry(&scene);
    let clock = plan.clock().unwrap();
    let light = |t: f64| sample_light(&scene.file, &clock, t);
    let irradiation = Irradiation {
        light: &light,
        normals: receivers.receivers.iter().map(|r| r.normal()).collect(),
        normals_enu: receivers.receivers.iter().map(|r| normal_enu(r.normal(), plan.north_heading_deg)).collect(),
    };
    let mut vis = CpuSunVisibility { bvh: &sky.bvh, receivers: &receivers.receivers };
    let (e, _) = match study::run_with(&plan.interval, &clock, &mut vis, Some(&irradiation), &mut |_, _| {}) {
        Ok(out) => out,
        Err(never) => match never {},
    };
    // The open probe against the same light integrated minute by minute, sun and sky.
    let (a, b) = (plan.interval.from_s, plan.interval.to_s);
    let (mut direct, mut diffuse) = (0.0, 0.0);
    let mut t = a;
    while t < b {
        let l = light(t + 30.0);
        let s = clock.sample(t + 30.0);
        direct += 60.0 * l.direct_normal * (s.dir().y as f64).max(0.0);
        diffuse += 60.0 * l.diffuse(glam::DVec3::Z);
        t += 60.0;
    }
    let kwh = |j: f64| j / 3.6e6;
    eprintln!(
        "open: direct {:.4} kWh/m² (minute sum {:.4}), diffuse {:.4} (minute sum {:.4}); beside the building {:.4} + {:.4}",
        kwh(e[0].direct_j),
        kwh(direct),
        kwh(e[0].diffuse_j),
        kwh(diffuse),
        kwh(e[1].direct_j),
        kwh(e[1].diffuse_j)
    );
    assert!((e[0].direct_j / direct - 1.0).abs() < 0.005, "direct");
    assert!((e[0].diffuse_j / diffuse - 1.0).abs() < 0.005, "diffuse");
    // A clear equinox day in the tropics: 5 to 8 kWh/m² of direct light on the ground.
    assert!((5.0..8.0).contains(&kwh(e[0].direct_j)));
    // The building's shade takes the morning's direct light, not the sky's (unoccluded) diffuse.
    assert!(e[1].direct_j < 0.8 * e[0].direct_j && (e[1].diffuse_j - e[0].diffuse_j).abs() < 1e-6 * e[0].diffuse_j);
    assert_eq!(e[2].direct_j, 0.0);
    assert!(e.iter().all(|x| x.direct_j.is_finite() && x.diffuse_j.is_finite() && x.diffuse_j >= 0.0));
}
