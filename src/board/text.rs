//! Text on the sheet: egui's Ubuntu Light laid out and rasterised with `ab_glyph` (kerned,
//! each glyph at its own bearing, coverage blended over what is drawn).

use ab_glyph::{point, Font, FontRef, GlyphId, PxScale, ScaleFont};

/// The board's typeface: egui's bundled Ubuntu Light, measured and drawn at any pixel size.
pub struct Type {
    font: FontRef<'static>,
}

impl Type {
    /// Load the bundled font; an error only if its bytes do not parse.
    pub fn new() -> Result<Self, String> {
        FontRef::try_from_slice(epaint_default_fonts::UBUNTU_LIGHT)
            .map(|font| Self { font })
            .map_err(|e| format!("the bundled font does not parse ({e})"))
    }

    fn glyph(&self, c: char) -> GlyphId {
        let id = self.font.glyph_id(c);
        if id.0 == 0 {
            self.font.glyph_id('?')
        } else {
            id
        }
    }

    /// Characters of `s` the font has no glyph for (drawn as '?').
    pub fn missing(&self, s: &str) -> Vec<char> {
        s.chars().filter(|c| !c.is_whitespace() && self.font.glyph_id(*c).0 == 0).collect()
    }

    /// Height above the baseline of a line of `size` pixels.
    pub fn ascent(&self, size: f64) -> f64 {
        self.font.as_scaled(PxScale::from(size as f32)).ascent() as f64
    }

    /// Advance width of `s` (pixels).
    pub fn width(&self, s: &str, size: f64) -> f64 {
        let sf = self.font.as_scaled(PxScale::from(size as f32));
        let mut w = 0.0f32;
        let mut prev: Option<GlyphId> = None;
        for c in s.chars() {
            let id = self.glyph(c);
            if let Some(p) = prev {
                w += sf.kern(p, id);
            }
            w += sf.h_advance(id);
            prev = Some(id);
        }
        w as f64
    }

    /// Draw `s` from `x` on `baseline` into RGB8 rows of `width` × `height`.
    #[allow(clippy::too_many_arguments)]
    pub fn draw(
        &self,
        rgb: &mut [u8],
        width: usize,
        height: usize,
        x: f64,
        baseline: f64,
        size: f64,
        s: &str,
        colour: [u8; 3],
    ) {
        let sf = self.font.as_scaled(PxScale::from(size as f32));
        let mut caret = x as f32;
        let mut prev: Option<GlyphId> = None;
        for c in s.chars() {
            let id = self.glyph(c);
            if let Some(p) = prev {
                caret += sf.kern(p, id);
            }
            let g = id.with_scale_and_position(sf.scale(), point(caret, baseline as f32));
            if let Some(outline) = self.font.outline_glyph(g) {
                let b = outline.px_bounds();
                outline.draw(|gx, gy, cov| {
                    let px = b.min.x as i64 + gx as i64;
                    let py = b.min.y as i64 + gy as i64;
                    if px < 0 || py < 0 || px >= width as i64 || py >= height as i64 {
                        return;
                    }
                    let k = (py as usize * width + px as usize) * 3;
                    let a = cov.clamp(0.0, 1.0);
                    for ch in 0..3 {
                        let under = rgb[k + ch] as f32;
                        rgb[k + ch] = (under + (colour[ch] as f32 - under) * a).round() as u8;
                    }
                });
            }
            caret += sf.h_advance(id);
            prev = Some(id);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kerned_widths_grow_with_text_and_size() {
        let t = Type::new().unwrap();
        let a = t.width("Centre", 40.0);
        assert!(a > 60.0 && a < 200.0, "{a}");
        assert!((t.width("Centre", 80.0) - 2.0 * a).abs() < 1.0);
        assert!(t.width("Centre 38.2 lx", 40.0) > a);
        assert!(t.missing("ΔE95 · lx·h × ° – — …").is_empty());
        assert_eq!(t.missing("→✓"), vec!['→', '✓']);
    }

    #[test]
    fn drawn_text_darkens_only_its_box() {
        let t = Type::new().unwrap();
        let (w, h) = (200, 60);
        let mut rgb = vec![255u8; w * h * 3];
        t.draw(&mut rgb, w, h, 10.0, 40.0, 40.0, "lux", [0, 0, 0]);
        let dark = |x0: usize, x1: usize, y0: usize, y1: usize| {
            (y0..y1)
                .flat_map(|y| (x0..x1).map(move |x| (x, y)))
                .filter(|(x, y)| rgb[(y * w + x) * 3] < 128)
                .count()
        };
        let width = t.width("lux", 40.0) as usize;
        assert!(dark(10, 10 + width + 2, 0, h) > 100);
        assert_eq!(dark(10 + width + 3, w, 0, h), 0);
        assert_eq!(
            dark(0, w, 45, h),
            0,
            "nothing below the baseline but descenders (none in 'lux')"
        );
    }
}
