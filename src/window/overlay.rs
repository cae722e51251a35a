//! The window's overlay: lines of text (frame time, the stages' and GPU passes' times, the
//! help) drawn into the frame's RGBA pixels before it is presented, over a darkened box in the
//! top-left corner. The glyphs come from the bundled DejaVu Sans (`assets/fonts`), rasterised
//! with ab_glyph; drawn on the CPU, the overlay costs no GPU pass.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont};

use crate::window::WindowError;

const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

pub struct Overlay {
    font: FontRef<'static>,
    scale: PxScale,
}

impl Overlay {
    pub fn new(px: f32) -> Result<Overlay, WindowError> {
        let font =
            FontRef::try_from_slice(FONT).map_err(|e| WindowError::Surface(format!("the overlay's font: {e}")))?;
        Ok(Overlay { font, scale: PxScale::from(px) })
    }

    /// Draws `lines` into `rgba` (width × height), top-left, white on a darkened box.
    pub fn draw(&self, rgba: &mut [u8], width: u32, height: u32, lines: &[String]) {
        if lines.is_empty() || rgba.len() != 4 * width as usize * height as usize {
            return;
        }
        let font = self.font.as_scaled(self.scale);
        let line_height = (font.height() + font.line_gap()).ceil();
        let text_width = lines.iter().map(|l| self.width_of(l)).fold(0.0f32, f32::max);
        let (pad, w, h) = (4.0, width as usize, height as usize);
        let box_w = ((text_width + 2.0 * pad) as usize).min(w);
        let box_h = ((line_height * lines.len() as f32 + 2.0 * pad) as usize).min(h);
        for y in 0..box_h {
            for x in 0..box_w {
                let p = &mut rgba[4 * (y * w + x)..4 * (y * w + x) + 3];
                p.iter_mut().for_each(|c| *c = (*c as u16 * 2 / 5) as u8);
            }
        }
        for (i, line) in lines.iter().enumerate() {
            let baseline = pad + font.ascent() + line_height * i as f32;
            let mut x = pad;
            let mut previous = None;
            for ch in line.chars() {
                let id = font.glyph_id(ch);
                if let Some(p) = previous {
                    x += font.kern(p, id);
                }
                let glyph = id.with_scale_and_position(self.scale, ab_glyph::point(x, baseline));
                x += font.h_advance(id);
                previous = Some(id);
                let Some(outline) = self.font.outline_glyph(glyph) else { continue };
                let bounds = outline.px_bounds();
                outline.draw(|gx, gy, coverage| {
                    let (px, py) = (bounds.min.x as i64 + gx as i64, bounds.min.y as i64 + gy as i64);
                    if px < 0 || py < 0 || px as usize >= w || py as usize >= h {
                        return;
                    }
                    let at = 4 * (py as usize * w + px as usize);
                    for c in &mut rgba[at..at + 3] {
                        *c = (*c as f32 * (1.0 - coverage) + 255.0 * coverage).round() as u8;
                    }
                });
            }
        }
    }

    fn width_of(&self, line: &str) -> f32 {
        let font = self.font.as_scaled(self.scale);
        line.chars().map(|c| font.h_advance(font.glyph_id(c))).sum()
    }
}

#[cfg(test)]
mod tests {
    use crate::window::overlay::*;

    #[test]
    fn text_lightens_a_darkened_box_and_leaves_the_rest() {
        let (w, h) = (200u32, 60u32);
        let mut rgba = vec![100u8; (4 * w * h) as usize];
        Overlay::new(14.0).unwrap().draw(&mut rgba, w, h, &["frame 12.3 ms".into(), "gbuffer 4.0".into()]);
        let at = |x: usize, y: usize| rgba[4 * (y * w as usize + x)];
        assert!((0..40).any(|y| (0..100).any(|x| at(x, y) > 200)), "glyphs are drawn white");
        assert_eq!(at(199, 59), 100, "outside the box nothing changes");
        assert!((0..40).any(|y| (0..100).any(|x| at(x, y) == 40)), "the box is darkened");
    }
}
