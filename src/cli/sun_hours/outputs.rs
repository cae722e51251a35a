//! What a study writes: `probes.csv`, `elements.csv`, the camera's image of hours
//! (`sun_hours.exr`, channel `sun_hours`, and `sun_hours.png`, a heat map with its colour bar
//! and dates), the ground seen from above (`ground.exr`, `ground.png`, areas outlined),
//! `areas.csv` with each area's verdict, and `summary.json`.

use std::fmt::Write as _;
use std::path::Path;

use glam::DVec2;

use crate::cli::sun_hours::StudyResult;
use crate::output::atomic;
use crate::output::write_exr_planes;
use crate::plot::heat_map::HeatMap;
use crate::renderer::sun_hours::twin::clock::instant;
use crate::renderer::sun_hours::twin::study::Exposure;
use crate::scene::Scene;

fn utc(s: Option<f64>) -> String {
    s.map(|s| instant(s).format("%Y-%m-%dT%H:%M:%SZ").to_string()).unwrap_or_default()
}

pub fn write_all(scene: &Scene, r: &StudyResult, dir: &Path) -> Result<(), String> {
    let title = title(r);
    let rec = &r.receivers;
    let e = &r.exposure;
    // Probes.
    let extra = |x: &Exposure| {
        if r.irradiation {
            format!(",{:.6},{:.6}", x.direct_j / 3.6e6, x.diffuse_j / 3.6e6)
        } else {
            String::new()
        }
    };
    let extra_header = if r.irradiation { ",direct_kwh_m2,diffuse_kwh_m2" } else { "" };
    let mut csv = format!("name,x,y,z,hours,first_sun_utc,last_sun_utc{extra_header}\n");
    for (k, i) in rec.probes.clone().enumerate() {
        let p = rec.receivers[i].point();
        let x = &e[i];
        let _ = writeln!(
            csv,
            "{},{},{},{},{:.6},{},{}{}",
            rec.probe_names[k],
            p.x,
            p.y,
            p.z,
            x.hours(),
            utc(x.first_s),
            utc(x.last_s),
            extra(x)
        );
        println!("probe {}: {:.3} h ({} to {})", rec.probe_names[k], x.hours(), utc(x.first_s), utc(x.last_s));
    }
    atomic::write(&dir.join("probes.csv"), csv.as_bytes()).map_err(|e| e.to_string())?;
    // Elements, both sides.
    let mut csv = format!("element,side,x,y,z,nx,ny,nz,hours,first_sun_utc,last_sun_utc{extra_header}\n");
    for (k, i) in rec.elements.clone().enumerate() {
        let (p, n) = (rec.receivers[i].point(), rec.receivers[i].normal());
        let side = if k < rec.element_count { "front" } else { "back" };
        let x = &e[i];
        let _ = writeln!(
            csv,
            "{},{side},{},{},{},{},{},{},{:.6},{},{}{}",
            k % rec.element_count.max(1),
            p.x,
            p.y,
            p.z,
            n.x,
            n.y,
            n.z,
            x.hours(),
            utc(x.first_s),
            utc(x.last_s),
            extra(x)
        );
    }
    atomic::write(&dir.join("elements.csv"), csv.as_bytes()).map_err(|e| e.to_string())?;
    // The camera's image.
    let px = &rec.pixels;
    let max_of = |v: &[Option<f64>]| v.iter().flatten().copied().fold(0.0, f64::max);
    let exact: Vec<Option<f64>> = px.receiver.iter().map(|r| r.map(|i| e[i as usize].hours())).collect();
    let plane = |v: &[Option<f64>]| -> Vec<f32> { v.iter().map(|h| h.unwrap_or(0.0) as f32).collect() };
    // With a frame technique, `sun_hours` is its image and `sun_hours_exact` the exact one.
    let pixel_hours = r.frames.as_ref().map_or(exact.clone(), |f| f.hours.clone());
    let (main, exact_plane) = (plane(&pixel_hours), plane(&exact));
    let error: Vec<Option<f64>> =
        pixel_hours.iter().zip(&exact).map(|(a, b)| a.zip(*b).map(|(a, b)| (a - b).abs() * 60.0)).collect();
    let error_plane = plane(&error);
    let kwh: Vec<Option<f64>> = px.receiver.iter().map(|i| i.map(|i| e[i as usize].irradiation_kwh())).collect();
    let kwh_plane = plane(&kwh);
    let mut planes: Vec<(&str, &[f32])> = vec![("sun_hours", &main)];
    if r.irradiation {
        planes.push(("irradiation_kwh_m2", &kwh_plane));
        HeatMap {
            title: &format!("{}\nirradiation, direct and diffuse", title.replace("Hours of direct sun", "Irradiation")),
            label: "kWh/m²",
            width: px.width,
            height: px.height,
            values: &kwh,
            max: max_of(&kwh).max(1e-6),
            outlines: Vec::new(),
            scale: 1,
        }
        .write_png(&dir.join("irradiation.png"))
        .map_err(|e| e.to_string())?;
    }
    if let Some(f) = &r.frames {
        planes.push(("sun_hours_exact", &exact_plane));
        planes.push(("error_minutes", &error_plane));
        HeatMap {
            title: &format!("{title}\n|{} - exact|, minutes", f.technique.name()),
            label: "minutes",
            width: px.width,
            height: px.height,
            values: &error,
            max: f.error_minutes[2].max(1.0),
            outlines: Vec::new(),
            scale: 1,
        }
        .write_png(&dir.join("sun_hours_error.png"))
        .map_err(|e| e.to_string())?;
    }
    write_exr_planes(px.width, px.height, &planes, &dir.join("sun_hours.exr")).map_err(|e| e.to_string())?;
    let span_hours = (r.plan.interval.to_s - r.plan.interval.from_s) / 3600.0;
    let image_title = match &r.frames {
        Some(f) => format!(
            "{title}\n{} ({} frames): median error {:.1} min, worst {:.0} min against the exact study",
            f.technique.name(),
            f.frames,
            f.error_minutes[0],
            f.error_minutes[2]
        ),
        None => title.clone(),
    };
    HeatMap {
        title: &image_title,
        label: "hours of sun",
        width: px.width,
        height: px.height,
        values: &pixel_hours,
        max: max_of(&pixel_hours).max(1e-3).min(span_hours),
        outlines: Vec::new(),
        scale: 1,
    }
    .write_png(&dir.join("sun_hours.png"))
    .map_err(|e| e.to_string())?;
    // The ground from above, north (-z at heading 0) up.
    let map = &rec.ground_map;
    let n = map.cells;
    let ground: Vec<Option<f64>> = rec.ground.clone().map(|i| Some(e[i].hours())).collect();
    write_exr_planes(n, n, &[("sun_hours", &plane(&ground))], &dir.join("ground.exr")).map_err(|e| e.to_string())?;
    let cell = map.size_m / n as f64;
    let lo = DVec2::from(map.centre) - 0.5 * map.size_m;
    let to_px = |p: &[f64; 2]| ((p[0] - lo.x) / cell, (p[1] - lo.y) / cell);
    let outlines = r.plan.desc.areas.iter().map(|a| (a.name.clone(), a.polygon.iter().map(to_px).collect())).collect();
    let ground_title = format!(
        "{title}\nthe ground from above: {:.0} m square around ({:.1}, {:.1}), x to the right, z down",
        map.size_m, map.centre[0], map.centre[1]
    );
    HeatMap {
        title: &ground_title,
        label: "hours of sun",
        width: n,
        height: n,
        values: &ground,
        max: max_of(&ground).max(1e-3).min(span_hours),
        outlines,
        scale: (600 / n).max(1),
    }
    .write_png(&dir.join("ground.png"))
    .map_err(|e| e.to_string())?;
    write_areas(r, &dir.join("areas.csv"))?;
    let summary = serde_json::json!({
        "scene": scene.path.display().to_string(),
        "from_utc": r.plan.from.to_rfc3339(),
        "to_utc": r.plan.to.to_rfc3339(),
        "step_s": r.plan.interval.step_s,
        "refine_s": r.plan.interval.refine_s,
        "technique": r.plan.technique.name(),
        "backend": format!("{:?}", r.backend).to_lowercase(),
        "receivers": rec.receivers.len(),
        "samples": r.stats.samples,
        "samples_above_horizon": r.stats.above_horizon,
        "flips": r.stats.flips,
        "refinement_queries": r.stats.refinement_queries,
        "grid_seconds": r.stats.grid_seconds,
        "refine_seconds": r.stats.refine_seconds,
        "frames": r.frames.as_ref().map(|f| serde_json::json!({
            "technique": f.technique.name(),
            "frames": f.frames,
            "seconds": f.seconds,
            "error_minutes_median": f.error_minutes[0],
            "error_minutes_p95": f.error_minutes[1],
            "error_minutes_max": f.error_minutes[2],
        })),
    });
    let json = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
    atomic::write(&dir.join("summary.json"), json.as_bytes()).map_err(|e| e.to_string())?;
    println!(
        "sun-hours: {} receivers, {} sun positions ({} above the horizon), {} crossings refined with {} queries; \
         {:.2} s sampling, {:.2} s refining; wrote {}",
        rec.receivers.len(),
        r.stats.samples,
        r.stats.above_horizon,
        r.stats.flips,
        r.stats.refinement_queries,
        r.stats.grid_seconds,
        r.stats.refine_seconds,
        dir.display()
    );
    Ok(())
}

fn title(r: &StudyResult) -> String {
    let p = &r.plan;
    let (a, b) = match p.zone {
        Some(z) => (
            p.from.with_timezone(&z).format("%Y-%m-%d %H:%M").to_string(),
            p.to.with_timezone(&z).format("%Y-%m-%d %H:%M %Z").to_string(),
        ),
        None => (p.from.format("%Y-%m-%d %H:%M").to_string(), p.to.format("%Y-%m-%d %H:%M UTC").to_string()),
    };
    format!("Hours of direct sun, {a} to {b}")
}

/// Whether `p` lies inside the polygon (even-odd rule).
pub fn inside(polygon: &[[f64; 2]], p: DVec2) -> bool {
    let mut inside = false;
    let n = polygon.len();
    for i in 0..n {
        let (a, b) = (polygon[i], polygon[(i + n - 1) % n]);
        if (a[1] > p.y) != (b[1] > p.y) && p.x < (b[0] - a[0]) * (p.y - a[1]) / (b[1] - a[1]) + a[0] {
            inside = !inside;
        }
    }
    inside
}

/// Per area: its ground cells, the fraction with at least `min_hours`, and the verdict.
pub fn area_fractions(r: &StudyResult) -> Vec<(String, usize, f64, bool)> {
    let rec = &r.receivers;
    let map = &rec.ground_map;
    r.plan
        .desc
        .areas
        .iter()
        .map(|a| {
            let (mut cells, mut lit) = (0usize, 0usize);
            for j in 0..map.cells {
                for i in 0..map.cells {
                    if inside(&a.polygon, map.cell_centre(i, j)) {
                        cells += 1;
                        let e: &Exposure = &r.exposure[rec.ground.start + (j * map.cells + i) as usize];
                        lit += (e.hours() >= a.min_hours) as usize;
                    }
                }
            }
            let fraction = if cells > 0 { lit as f64 / cells as f64 } else { 0.0 };
            (a.name.clone(), cells, fraction, cells > 0 && fraction >= a.min_fraction)
        })
        .collect()
}

fn write_areas(r: &StudyResult, path: &Path) -> Result<(), String> {
    let mut csv = String::from("name,cells,fraction_at_least_min_hours,min_hours,min_fraction,pass\n");
    for ((name, cells, fraction, pass), a) in area_fractions(r).into_iter().zip(&r.plan.desc.areas) {
        let _ = writeln!(csv, "{name},{cells},{fraction:.4},{},{},{pass}", a.min_hours, a.min_fraction);
        let verdict = if pass { "PASS" } else { "FAIL" };
        if cells == 0 {
            println!("area {name}: FAIL (no ground cell lies inside it: a finer or larger [sun_hours.ground])");
        } else {
            println!(
                "area {name}: {verdict}: {:.1}% of it gets at least {} h of sun (needs {:.0}%)",
                100.0 * fraction,
                a.min_hours,
                100.0 * a.min_fraction
            );
        }
    }
    atomic::write(path, csv.as_bytes()).map_err(|e| e.to_string())
}
