//! The windows' text overlay (frame time, the stages' and GPU passes' times, the help): lines
//! of text over a darkened box in the top-left corner. The glyphs come from the bundled DejaVu
//! Sans (`assets/fonts`), rasterised once with ab_glyph into an atlas (`GlyphAtlas`); a frame's
//! text is laid out as quads on whole pixels (`GlyphAtlas::layout`), which the overlay pass
//! (`renderer::overlay`) draws over the presented image and `draw`, its CPU twin, draws into
//! RGBA pixels. The blending both do: the box keeps 0.4 of what is under it; a glyph mixes
//! white in by its coverage.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont};
use bytemuck::{Pod, Zeroable};

const FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// The characters the atlas holds (printable ASCII); others are drawn as '?'.
const FIRST: char = ' ';
const LAST: char = '~';

/// How much of what lies under the box it keeps.
pub const BOX_KEEPS: f32 = 0.4;

/// Why the overlay has no font.
#[derive(Debug, thiserror::Error)]
#[error("the overlay's font: {0}")]
pub struct FontError(String);

crate::message_of!(FontError);

/// Where one character's glyph lies in the atlas, and how it sits on the pen.
#[derive(Debug, Clone, Copy, Default)]
struct Glyph {
    /// Top-left texel in the atlas, and size.
    at: (u32, u32),
    size: (u32, u32),
    /// From the pen (whole pixels, on the baseline) to the glyph's top-left pixel.
    offset: (i32, i32),
}

/// One quad of a frame's overlay, as `overlay.vert` reads it: a rectangle of target pixels
/// and, for a glyph, the atlas texel under its top-left corner.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct OverlayQuad {
    /// x0, y0, x1, y1 (exclusive) in the target's pixels.
    pub rect: [i32; 4],
    /// x, y: the atlas texel at (x0, y0); z: 1 for a glyph, 0 for the darkened box.
    pub atlas: [u32; 4],
}

impl OverlayQuad {
    pub fn is_glyph(&self) -> bool {
        self.atlas[2] == 1
    }
}

/// The glyphs of one size, rasterised once: coverage bytes, `width` × `height`.
pub struct GlyphAtlas {
    pub width: u32,
    pub height: u32,
    pub coverage: Vec<u8>,
    glyphs: Vec<Glyph>,
    advances: Vec<f32>,
    line_height: f32,
    ascent: f32,
}

impl GlyphAtlas {
    /// The atlas of printable ASCII at `px` pixels.
    pub fn new(px: f32) -> Result<GlyphAtlas, FontError> {
        let font = FontRef::try_from_slice(FONT).map_err(|e| FontError(e.to_string()))?;
        let scale = PxScale::from(px);
        let scaled = font.as_scaled(scale);
        let chars: Vec<char> = (FIRST..=LAST).collect();
        // Each glyph rasterised with its pen at (0, 0) on the baseline, into a row of cells.
        let mut cells = Vec::with_capacity(chars.len());
        for &c in &chars {
            let id = scaled.glyph_id(c);
            let outline = font.outline_glyph(id.with_scale_and_position(scale, ab_glyph::point(0.0, 0.0)));
            let cell = outline.map(|o| {
                let b = o.px_bounds();
                let (w, h) = ((b.max.x - b.min.x) as u32, (b.max.y - b.min.y) as u32);
                let mut pixels = vec![0u8; (w * h) as usize];
                o.draw(|x, y, coverage| {
                    if x < w && y < h {
                        pixels[(y * w + x) as usize] = (coverage.clamp(0.0, 1.0) * 255.0).round() as u8;
                    }
                });
                ((b.min.x as i32, b.min.y as i32), (w, h), pixels)
            });
            cells.push((scaled.h_advance(id), cell));
        }
        // Shelf packing: a row of glyphs 512 texels wide, a texel apart.
        const ROW: u32 = 512;
        let (mut x, mut y, mut row_height) = (0u32, 0u32, 0u32);
        let mut glyphs = Vec::with_capacity(cells.len());
        for (_, cell) in &cells {
            let Some((offset, (w, h), _)) = cell else {
                glyphs.push(Glyph::default());
                continue;
            };
            if x + w > ROW {
                (x, y, row_height) = (0, y + row_height + 1, 0);
            }
            glyphs.push(Glyph { at: (x, y), size: (*w, *h), offset: *offset });
            x += w + 1;
            row_height = row_height.max(*h);
        }
        let (width, height) = (ROW, (y + row_height).max(1));
        let mut coverage = vec![0u8; (width * height) as usize];
        for (glyph, (_, cell)) in glyphs.iter().zip(&cells) {
            let Some((_, (w, h), pixels)) = cell else { continue };
            for row in 0..*h {
                let from = (row * w) as usize;
                let to = ((glyph.at.1 + row) * width + glyph.at.0) as usize;
                coverage[to..to + *w as usize].copy_from_slice(&pixels[from..from + *w as usize]);
            }
        }
        Ok(GlyphAtlas {
            width,
            height,
            coverage,
            glyphs,
            advances: cells.iter().map(|(a, _)| *a).collect(),
            line_height: (scaled.height() + scaled.line_gap()).ceil(),
            ascent: scaled.ascent(),
        })
    }

    fn index(c: char) -> usize {
        let c = if (FIRST..=LAST).contains(&c) { c } else { '?' };
        c as usize - FIRST as usize
    }

    /// `lines` from the top-left corner at `origin` of a `width` × `height` target: the
    /// darkened box first, then a quad for each visible glyph, all clipped to the target.
    pub fn layout(&self, lines: &[String], origin: (i32, i32), (width, height): (u32, u32)) -> Vec<OverlayQuad> {
        if lines.is_empty() {
            return Vec::new();
        }
        let pad = 4.0;
        let text_width =
            lines.iter().map(|l| l.chars().map(|c| self.advances[Self::index(c)]).sum::<f32>()).fold(0.0f32, f32::max);
        let (w, h) = (width as i32, height as i32);
        let clip = |r: [i32; 4]| [r[0].max(0), r[1].max(0), r[2].min(w), r[3].min(h)];
        let box_w = (text_width + 2.0 * pad) as i32;
        let box_h = (self.line_height * lines.len() as f32 + 2.0 * pad) as i32;
        let mut quads =
            vec![OverlayQuad { rect: clip([origin.0, origin.1, origin.0 + box_w, origin.1 + box_h]), atlas: [0; 4] }];
        for (i, line) in lines.iter().enumerate() {
            let baseline = (pad + self.ascent + self.line_height * i as f32).round() as i32 + origin.1;
            let mut pen = pad;
            for c in line.chars() {
                let k = Self::index(c);
                let g = self.glyphs[k];
                let x0 = pen.round() as i32 + g.offset.0 + origin.0;
                let y0 = baseline + g.offset.1;
                pen += self.advances[k];
                if g.size.0 == 0 || g.size.1 == 0 {
                    continue;
                }
                let full = [x0, y0, x0 + g.size.0 as i32, y0 + g.size.1 as i32];
                let r = clip(full);
                if r[0] >= r[2] || r[1] >= r[3] {
                    continue;
                }
                let at = [g.at.0 + (r[0] - full[0]) as u32, g.at.1 + (r[1] - full[1]) as u32, 1, 0];
                quads.push(OverlayQuad { rect: r, atlas: at });
            }
        }
        quads.retain(|q| q.rect[0] < q.rect[2] && q.rect[1] < q.rect[3]);
        quads
    }

    /// The atlas as the overlay pass reads it: four coverage bytes to a word.
    pub fn words(&self) -> Vec<u32> {
        self.coverage.chunks(4).map(|c| c.iter().rev().fold(0u32, |w, &b| (w << 8) | b as u32)).collect()
    }

    /// The CPU twin of the overlay pass: `quads` drawn into `rgba` (`width` × `height`).
    pub fn draw(&self, rgba: &mut [u8], width: u32, height: u32, quads: &[OverlayQuad]) {
        if rgba.len() != 4 * width as usize * height as usize {
            return;
        }
        let w = width as usize;
        for q in quads {
            let [x0, y0, x1, y1] = q.rect.map(|v| v.max(0) as usize);
            for y in y0..y1.min(height as usize) {
                for x in x0..x1.min(w) {
                    let p = &mut rgba[4 * (y * w + x)..4 * (y * w + x) + 3];
                    if q.is_glyph() {
                        let (u, v) = (q.atlas[0] as usize + x - x0, q.atlas[1] as usize + y - y0);
                        let a = self.coverage[v * self.width as usize + u] as f32 / 255.0;
                        p.iter_mut().for_each(|c| *c = (*c as f32 * (1.0 - a) + 255.0 * a).round() as u8);
                    } else {
                        p.iter_mut().for_each(|c| *c = (*c as f32 * BOX_KEEPS).round() as u8);
                    }
                }
            }
        }
    }
}

/// The overlay at one size: its atlas, and text drawn on the CPU (`daylit view`, and AR's CPU
/// composition).
pub struct Overlay {
    pub atlas: GlyphAtlas,
}

impl Overlay {
    pub fn new(px: f32) -> Result<Overlay, FontError> {
        Ok(Overlay { atlas: GlyphAtlas::new(px)? })
    }

    /// Draws `lines` into `rgba` (width × height), top-left, white on a darkened box.
    pub fn draw(&self, rgba: &mut [u8], width: u32, height: u32, lines: &[String]) {
        let quads = self.atlas.layout(lines, (0, 0), (width, height));
        self.atlas.draw(rgba, width, height, &quads);
    }
}

#[cfg(test)]
mod tests {
    use crate::overlay::*;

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

    #[test]
    fn quads_stay_inside_the_target_and_their_atlas() {
        let atlas = GlyphAtlas::new(14.0).unwrap();
        let lines = vec!["a long line of text, longer than the target is wide: 0123456789".to_string(); 8];
        let quads = atlas.layout(&lines, (3, 5), (120, 50));
        assert!(quads.len() > 10 && !quads[0].is_glyph() && quads[1..].iter().all(|q| q.is_glyph()));
        for q in &quads {
            let [x0, y0, x1, y1] = q.rect;
            assert!(0 <= x0 && x0 < x1 && x1 <= 120 && 0 <= y0 && y0 < y1 && y1 <= 50, "{q:?}");
            if q.is_glyph() {
                assert!(q.atlas[0] + (x1 - x0) as u32 <= atlas.width && q.atlas[1] + (y1 - y0) as u32 <= atlas.height);
            }
        }
        assert_eq!(quads[0].rect[..2], [3, 5], "the box starts at the origin");
        assert!(atlas.layout(&[], (0, 0), (120, 50)).is_empty());
    }

    #[test]
    fn the_atlas_words_hold_its_bytes_low_byte_first() {
        let atlas = GlyphAtlas::new(12.0).unwrap();
        let words = atlas.words();
        for (i, &b) in atlas.coverage.iter().enumerate() {
            assert_eq!((words[i / 4] >> (8 * (i % 4))) as u8, b);
        }
        assert!(atlas.coverage.contains(&255), "some glyph covers a whole pixel");
    }
}
