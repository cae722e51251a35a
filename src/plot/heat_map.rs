//! A scalar field as a colour image with its colour bar, its title and, optionally, outlines
//! drawn over it (the sun-hours maps). Values are mapped linearly from 0 to `max` through a
//! perceptually ordered map (viridis); cells with no value are grey.

use std::path::Path;

use plotters::prelude::*;

use crate::output::{write_rgb_png, OutputError};
use crate::plot::{compact, register_font};

/// Viridis at nine evenly spaced stops (matplotlib's table, rounded to 8 bits).
const VIRIDIS: [[u8; 3]; 9] = [
    [68, 1, 84],
    [71, 45, 123],
    [59, 82, 139],
    [44, 114, 142],
    [33, 145, 140],
    [40, 174, 128],
    [94, 201, 98],
    [173, 220, 48],
    [253, 231, 37],
];

/// The colour of `t` in 0..1 (clamped).
pub fn viridis(t: f64) -> [u8; 3] {
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    [0, 1, 2].map(|c| (a[c] as f64 + (b[c] as f64 - a[c] as f64) * f).round() as u8)
}

pub struct HeatMap<'a> {
    pub title: &'a str,
    /// The colour bar's label (with the unit).
    pub label: &'a str,
    pub width: u32,
    pub height: u32,
    /// Row-major from the top, `None` where there is nothing (drawn grey).
    pub values: &'a [Option<f64>],
    /// The value at the top of the colour bar.
    pub max: f64,
    /// Closed outlines in the values' pixels, each with its label.
    pub outlines: Vec<(String, Vec<(f64, f64)>)>,
    /// Each value is drawn as a square this many pixels wide (a coarse grid stays legible).
    pub scale: u32,
}

const BAR: u32 = 110;
const LINE: u32 = 19;
const MARGIN: u32 = 8;

impl HeatMap<'_> {
    pub fn write_png(&self, path: &Path) -> Result<(), OutputError> {
        register_font();
        let scale = self.scale.max(1);
        let (vw, vh) = (self.width.max(1), self.height.max(1));
        let (w, h) = (vw * scale, vh * scale);
        let lines: Vec<&str> = self.title.lines().collect();
        let top = 12 + LINE * lines.len() as u32;
        let (total_w, total_h) = (w + BAR + 2 * MARGIN, (h + top + MARGIN).max(200));
        let mut buffer = vec![255u8; (total_w * total_h * 3) as usize];
        let max = if self.max.is_finite() && self.max > 0.0 { self.max } else { 1.0 };
        let put = |buffer: &mut [u8], x: u32, y: u32, c: [u8; 3]| {
            let i = ((y * total_w + x) * 3) as usize;
            buffer[i..i + 3].copy_from_slice(&c);
        };
        for y in 0..h {
            for x in 0..w {
                let c = match self.values.get(((y / scale) * vw + x / scale) as usize).copied().flatten() {
                    Some(v) => viridis(v / max),
                    None => [160, 160, 160],
                };
                put(&mut buffer, MARGIN + x, top + y, c);
            }
        }
        let (bar_x, bar_w, bar_h) = (MARGIN + w + 16, 18u32, h.max(120) - 10);
        for y in 0..bar_h {
            let c = viridis(1.0 - y as f64 / (bar_h - 1).max(1) as f64);
            for x in 0..bar_w {
                put(&mut buffer, bar_x + x, top + y, c);
            }
        }
        {
            let root = BitMapBackend::with_buffer(&mut buffer, (total_w, total_h)).into_drawing_area();
            let text = ("sans-serif", 15).into_font().color(&BLACK);
            for (k, line) in lines.iter().enumerate() {
                root.draw_text(line, &text, (MARGIN as i32, 6 + (k as u32 * LINE) as i32))
                    .map_err(|e| e.to_string())?;
            }
            let small = ("sans-serif", 12).into_font().color(&BLACK);
            for k in 0..=4 {
                let v = max * k as f64 / 4.0;
                let y = top as i32 + ((bar_h - 1) as f64 * (1.0 - k as f64 / 4.0)) as i32 - 6;
                root.draw_text(&compact(&v), &small, ((bar_x + bar_w + 4) as i32, y)).map_err(|e| e.to_string())?;
            }
            root.draw_text(self.label, &small, (bar_x as i32 - 4, (top + bar_h + 4) as i32))
                .map_err(|e| e.to_string())?;
            for (name, points) in &self.outlines {
                let at = |p: &(f64, f64)| {
                    ((MARGIN as f64 + p.0 * scale as f64) as i32, (top as f64 + p.1 * scale as f64) as i32)
                };
                let mut path: Vec<(i32, i32)> = points.iter().map(at).collect();
                if let Some(&first) = path.first() {
                    path.push(first);
                }
                root.draw(&PathElement::new(path.clone(), WHITE.stroke_width(2))).map_err(|e| e.to_string())?;
                if let Some(&(x, y)) = path.first() {
                    root.draw_text(name, &("sans-serif", 12).into_font().color(&WHITE), (x + 3, y + 3))
                        .map_err(|e| e.to_string())?;
                }
            }
            root.present().map_err(|e| e.to_string())?;
        }
        write_rgb_png(total_w, total_h, &buffer, path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_runs_dark_to_bright_and_clamps() {
        assert_eq!(viridis(0.0), VIRIDIS[0]);
        assert_eq!(viridis(1.0), VIRIDIS[8]);
        assert_eq!(viridis(-3.0), VIRIDIS[0]);
        assert_eq!(viridis(f64::NAN), VIRIDIS[0]);
        let luma = |c: [u8; 3]| 0.3 * c[0] as f64 + 0.59 * c[1] as f64 + 0.11 * c[2] as f64;
        let steps: Vec<f64> = (0..=20).map(|i| luma(viridis(i as f64 / 20.0))).collect();
        assert!(steps.windows(2).all(|w| w[1] > w[0]), "{steps:?}");
    }
}
