//! Plots the benchmarks write as PNG (plotters, labelled with the embedded DejaVu Sans): lines
//! of measurements on linear or log axes, points with a front marked. Nothing here renders.

pub mod heat_map;

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;

use crate::output::atomic;
use crate::output::OutputError;

const FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");
const PALETTE: [RGBColor; 13] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(0, 0, 128),
    RGBColor(128, 128, 0),
    RGBColor(0, 0, 0),
];

/// 1500 -> "1.5k", 4e6 -> "4M", 0.25 -> "0.25": tick labels that stay short on log axes.
pub fn compact(v: &f64) -> String {
    let v = *v;
    let trim = |s: String| {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    match v.abs() {
        a if a >= 1e6 => format!("{}M", trim(format!("{:.2}", v / 1e6))),
        a if a >= 1e3 => format!("{}k", trim(format!("{:.2}", v / 1e3))),
        a if a >= 1.0 || a == 0.0 => trim(format!("{v:.2}")),
        a if a >= 1e-3 => trim(format!("{:.3}", v)).to_string(),
        _ => format!("{v:.0e}"),
    }
}

pub(crate) fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// One line of a chart: its name and (x, y) points.
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// A chart of lines (or, with `points_only`, a scatter), on logarithmic axes when `log_log`,
/// with an optional front drawn over it as a black line (a Pareto front).
pub struct LineChart<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub log_log: bool,
    pub series: Vec<Series>,
    pub points_only: bool,
    /// Drawn in black over the series and named "Pareto front" in the legend; empty: none.
    pub front: Vec<(f64, f64)>,
}

fn range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        return (1.0, 10.0);
    }
    if log {
        (lo / 1.5, hi * 1.5)
    } else {
        let pad = 0.05 * (hi - lo).max(1e-9);
        (lo - pad, hi + pad)
    }
}

impl LineChart<'_> {
    /// Writes the chart as a PNG of `width` x `height` pixels.
    pub fn write_png(&self, path: &Path, width: u32, height: u32) -> Result<(), OutputError> {
        register_font();
        let mut buffer = vec![0u8; (width * height * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buffer, (width, height)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| e.to_string())?;
            let all = || self.series.iter().flat_map(|s| s.points.iter());
            let (x0, x1) = range(all().map(|p| p.0), self.log_log);
            let (y0, y1) = range(all().map(|p| p.1), self.log_log);
            let mut builder = ChartBuilder::on(&root);
            builder.caption(self.title, ("sans-serif", 20)).margin(12).x_label_area_size(40).y_label_area_size(60);
            macro_rules! draw {
                ($chart:expr) => {{
                    let mut chart = $chart;
                    chart
                        .configure_mesh()
                        .x_desc(self.x_label)
                        .y_desc(self.y_label)
                        .x_label_formatter(&compact)
                        .y_label_formatter(&compact)
                        .label_style(("sans-serif", 13))
                        .draw()
                        .map_err(|e| e.to_string())?;
                    for (k, s) in self.series.iter().enumerate() {
                        let colour = PALETTE[k % PALETTE.len()];
                        let pts: Vec<(f64, f64)> =
                            s.points.iter().copied().filter(|p| p.0.is_finite() && p.1.is_finite()).collect();
                        let width = if self.points_only { 0 } else { 2 };
                        chart
                            .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(width)))
                            .map_err(|e| e.to_string())?
                            .label(s.name.clone())
                            .legend(move |(x, y)| Circle::new((x + 9, y), 4, colour.filled()));
                        chart
                            .draw_series(
                                pts.iter()
                                    .map(|&p| Circle::new(p, if self.points_only { 4 } else { 3 }, colour.filled())),
                            )
                            .map_err(|e| e.to_string())?;
                    }
                    if !self.front.is_empty() {
                        chart
                            .draw_series(LineSeries::new(self.front.clone(), BLACK.stroke_width(2)))
                            .map_err(|e| e.to_string())?
                            .label("Pareto front")
                            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(2)));
                        chart
                            .draw_series(self.front.iter().map(|&p| Circle::new(p, 6, BLACK.stroke_width(2))))
                            .map_err(|e| e.to_string())?;
                    }
                    chart
                        .configure_series_labels()
                        .background_style(WHITE.mix(0.6))
                        .border_style(BLACK)
                        .label_font(("sans-serif", 13))
                        // Scatters of error against cost crowd the lower left (the front).
                        .position(if self.points_only {
                            SeriesLabelPosition::UpperRight
                        } else {
                            SeriesLabelPosition::UpperLeft
                        })
                        .draw()
                        .map_err(|e| e.to_string())?;
                }};
            }
            if self.log_log {
                draw!(builder
                    .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
                    .map_err(|e| e.to_string())?);
            } else {
                draw!(builder.build_cartesian_2d(x0..x1, y0..y1).map_err(|e| e.to_string())?);
            }
            root.present().map_err(|e| e.to_string())?;
        }
        let img = image::RgbImage::from_raw(width, height, buffer)
            .ok_or(OutputError::Encode("plot buffer has the wrong size".into()))?;
        atomic::write_with(path, |w| {
            img.write_to(w, image::ImageFormat::Png).map_err(|e| OutputError::Encode(format!("cannot write PNG: {e}")))
        })
    }
}

/// Least-squares slope of log y against log x: the exponent k of y ~ x^k.
pub fn fitted_exponent(points: &[(f64, f64)]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = points.iter().filter(|p| p.0 > 0.0 && p.1 > 0.0).map(|p| (p.0.ln(), p.1.ln())).collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// One row of an interval chart: a value with its interval; `highlight` Some(true) draws it
/// red (worse), Some(false) green (better), None grey.
pub struct IntervalRow {
    pub label: String,
    pub low: f64,
    pub value: f64,
    pub high: f64,
    pub highlight: Option<bool>,
}

/// Horizontal intervals, one row each, over a shaded band of values that count as unchanged
/// (a comparison's ratios with their confidence intervals).
pub struct IntervalChart<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub rows: Vec<IntervalRow>,
    pub band: (f64, f64),
}

impl IntervalChart<'_> {
    /// Writes the chart as a PNG, as tall as its rows need.
    pub fn write_png(&self, path: &Path) -> Result<(), OutputError> {
        register_font();
        let (width, row_px) = (900u32, 22u32);
        let height = 120 + row_px * self.rows.len().max(1) as u32;
        let mut buffer = vec![0u8; (width * height * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buffer, (width, height)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| e.to_string())?;
            let values = self.rows.iter().flat_map(|r| [r.low, r.high]).chain([self.band.0, self.band.1]);
            let (x0, x1) = range(values, false);
            let n = self.rows.len().max(1) as f64;
            let mut chart = ChartBuilder::on(&root)
                .caption(self.title, ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(260)
                .build_cartesian_2d(x0..x1, -0.5..n - 0.5)
                .map_err(|e| e.to_string())?;
            let labels: Vec<String> = self.rows.iter().map(|r| r.label.clone()).collect();
            let label_of = |y: &f64| {
                let k = y.round();
                if (y - k).abs() < 1e-6 && k >= 0.0 {
                    labels.get(k as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            };
            chart
                .configure_mesh()
                .x_desc(self.x_label)
                .y_labels(self.rows.len().max(1) + 1)
                .y_label_formatter(&label_of)
                .x_label_formatter(&compact)
                .disable_y_mesh()
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(|e| e.to_string())?;
            let shade = RGBColor(220, 220, 220);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(self.band.0, -0.5), (self.band.1, n - 0.5)],
                    shade.filled(),
                )))
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(LineSeries::new(vec![(1.0, -0.5), (1.0, n - 0.5)], BLACK.stroke_width(1)))
                .map_err(|e| e.to_string())?;
            for (k, r) in self.rows.iter().enumerate() {
                let colour = match r.highlight {
                    Some(true) => RGBColor(214, 39, 40),
                    Some(false) => RGBColor(44, 160, 44),
                    None => RGBColor(90, 90, 90),
                };
                let y = k as f64;
                chart
                    .draw_series(LineSeries::new(vec![(r.low, y), (r.high, y)], colour.stroke_width(3)))
                    .map_err(|e| e.to_string())?;
                chart
                    .draw_series(std::iter::once(Circle::new((r.value, y), 4, colour.filled())))
                    .map_err(|e| e.to_string())?;
            }
            root.present().map_err(|e| e.to_string())?;
        }
        let img = image::RgbImage::from_raw(width, height, buffer)
            .ok_or(OutputError::Encode("plot buffer has the wrong size".into()))?;
        atomic::write_with(path, |w| {
            img.write_to(w, image::ImageFormat::Png).map_err(|e| OutputError::Encode(format!("cannot write PNG: {e}")))
        })
    }
}

#[cfg(test)]
mod tests {
    use crate::plot::*;

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(compact(&1500.0), "1.5k");
        assert_eq!(compact(&4e6), "4M");
        assert_eq!(compact(&0.25), "0.25");
        assert_eq!(compact(&10.0), "10");
        assert_eq!(compact(&1e-4), "1e-4");
    }

    #[test]
    fn exponent_of_a_power_law_is_recovered() {
        let pts: Vec<(f64, f64)> = (1..8).map(|i| (10f64.powi(i), 3.0 * 10f64.powi(i).powf(0.75))).collect();
        assert!((fitted_exponent(&pts).unwrap() - 0.75).abs() < 1e-12);
    }

    #[test]
    fn a_chart_is_written_as_png() {
        let dir = std::env::temp_dir().join(format!("daylit-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("chart.png");
        let chart = LineChart {
            title: "test",
            x_label: "triangles",
            y_label: "ms",
            log_log: true,
            series: vec![Series { name: "a".into(), points: vec![(1e3, 0.1), (1e6, 10.0)] }],
            points_only: true,
            front: vec![(1e3, 0.1), (1e6, 10.0)],
        };
        chart.write_png(&path, 320, 240).unwrap();
        let img = image::open(&path).unwrap();
        assert_eq!((img.width(), img.height()), (320, 240));
        // Something other than the white background was drawn.
        assert!(img.to_rgb8().pixels().any(|p| p.0 != [255, 255, 255]));
    }
}
