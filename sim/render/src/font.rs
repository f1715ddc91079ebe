//! The text overlay, drawn on the CPU after readback with the embedded DejaVu Sans (a
//! TrueType font rasterised by `ab_glyph`), so text is the same on every adapter.
//!
//! The text size follows the pane: a line (ascent plus descent) is `10 + height / 40` pixels
//! tall (19 px at 360 rows, 28 px at 720, 37 px at 1080; capitals are 0.63 of it), at most
//! `width / 26` so that a 45-character line fits a narrow pane (16.4 px in a 427x360 pane of a
//! 3 x 2 grid of 1280x720, 24.6 px in a 640x720 half of a side-by-side pair), at least
//! [`MIN_PX`]. Glyphs are rasterised once per character and quarter-pixel position and kept.

use std::collections::HashMap;

use ab_glyph::{Font, FontRef, GlyphId, PxScale, ScaleFont, point};

/// DejaVu Sans (see assets/fonts/DejaVuSans.LICENSE).
const FONT_BYTES: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
/// Smallest text size, px.
const MIN_PX: f32 = 10.0;
/// Padding inside the box and margin between the box and the pane's corner, in text heights.
const PAD_EM: f32 = 0.3;
/// Sub-pixel positions a glyph is rasterised at, per pixel.
const SUBPIXEL: f32 = 4.0;
/// The overlay's text colour.
const WHITE: [u8; 3] = [255, 255, 255];
/// The glyph cache is emptied when it holds this many bitmaps.
const MAX_CACHED: usize = 4096;
/// A colour channel behind the box: 2/5 of its value.
const DIM: [u8; 256] = {
    let mut table = [0u8; 256];
    let mut v = 0;
    while v < 256 {
        table[v] = (v * 2 / 5) as u8;
        v += 1;
    }
    table
};

/// The text size (ascent plus descent) for a `width` x `height` pane, px.
pub(crate) fn text_px(width: u32, height: u32) -> f32 {
    (10.0 + height as f32 / 40.0).min(width as f32 / 26.0).max(MIN_PX)
}

/// The embedded font, or `None` if it does not parse (it does: a test checks).
fn font() -> Option<FontRef<'static>> {
    FontRef::try_from_slice(FONT_BYTES).ok()
}

/// A window of an RGBA image: the pixels of rows `y..y + height`, columns `x..x + width`.
pub(crate) struct Pane<'a> {
    /// The whole image, row-major RGBA.
    pub(crate) pixels: &'a mut [u8],
    /// Bytes per row of `pixels`.
    pub(crate) stride: usize,
    /// Left column of the window.
    pub(crate) x: u32,
    /// Top row of the window.
    pub(crate) y: u32,
    /// Width of the window.
    pub(crate) width: u32,
    /// Height of the window.
    pub(crate) height: u32,
}

/// One rasterised glyph: coverage (0..=255) of a box `width` pixels wide (rows of
/// `coverage`) whose top-left corner is `(dx, dy)` from the pen position on the baseline.
struct Bitmap {
    dx: i32,
    dy: i32,
    width: u32,
    coverage: Vec<u8>,
}

/// Lays out and draws overlay text at one size, keeping the glyphs it rasterised.
pub(crate) struct Overlay {
    font: Option<FontRef<'static>>,
    scale: PxScale,
    cache: HashMap<(GlyphId, u8), Option<Bitmap>>,
}

impl Overlay {
    /// The overlay of `width` x `height` panes ([`text_px`]).
    pub(crate) fn new(width: u32, height: u32) -> Self {
        Self {
            font: font(),
            scale: PxScale::from(text_px(width, height)),
            cache: HashMap::new(),
        }
    }

    /// Text size, px.
    fn px(&self) -> f32 {
        self.scale.y
    }

    /// Padding and margin, px.
    fn pad(&self) -> u32 {
        (self.px() * PAD_EM).round().max(1.0) as u32
    }

    /// Distance between baselines, px.
    fn line_height(&self) -> f32 {
        match &self.font {
            Some(f) => {
                let s = f.as_scaled(self.scale);
                (s.height() + s.line_gap()).ceil()
            }
            None => self.px().ceil(),
        }
    }

    /// Width of `line`, px (advances and kerning).
    fn line_width(&self, line: &str) -> f32 {
        let Some(f) = &self.font else { return 0.0 };
        let s = f.as_scaled(self.scale);
        let mut width = 0.0;
        let mut previous = None;
        for c in line.chars() {
            let id = s.glyph_id(c);
            if let Some(p) = previous {
                width += s.kern(p, id);
            }
            width += s.h_advance(id);
            previous = Some(id);
        }
        width
    }

    /// The rectangle `(x0, y0, x1, y1)` (exclusive ends, clipped to a `width` x `height` pane)
    /// that the overlay of `lines` covers, or `None` when there is nothing to draw.
    pub(crate) fn rect(&self, lines: &[String], width: u32, height: u32) -> Option<(u32, u32, u32, u32)> {
        let text_w = lines.iter().map(|l| self.line_width(l)).fold(0.0f32, f32::max);
        if lines.is_empty() || text_w <= 0.0 {
            return None;
        }
        let pad = self.pad();
        let (x0, y0) = (pad, pad);
        let x1 = x0 + 2 * pad + text_w.ceil() as u32;
        let y1 = y0 + 2 * pad + (lines.len() as f32 * self.line_height()).ceil() as u32;
        (x0 < width && y0 < height).then(|| (x0, y0, x1.min(width), y1.min(height)))
    }

    /// The size `(width, height)` of the box [`Overlay::draw_box`] needs for one line of
    /// `text`, px (padding included).
    pub(crate) fn box_size(&self, text: &str) -> (u32, u32) {
        let pad = self.pad();
        (
            2 * pad + self.line_width(text).ceil() as u32,
            2 * pad + self.line_height().ceil() as u32,
        )
    }

    /// Draws `lines` top-left in `pane`: white text on a darkened box.
    pub(crate) fn draw(&mut self, pane: &mut Pane<'_>, lines: &[String]) {
        let Some(rect) = self.rect(lines, pane.width, pane.height) else {
            return;
        };
        self.draw_box(pane, rect, lines, WHITE);
    }

    /// Draws `lines` in `rgb` on a darkened box covering `(x0, y0, x1, y1)` (pane coordinates,
    /// exclusive ends, inside the pane), the text a padding in from its top-left corner and
    /// clipped to the box.
    pub(crate) fn draw_box(&mut self, pane: &mut Pane<'_>, rect: (u32, u32, u32, u32), lines: &[String], rgb: [u8; 3]) {
        let (x0, y0) = (rect.0, rect.1);
        let (x1, y1) = (rect.2.min(pane.width), rect.3.min(pane.height));
        for y in y0..y1 {
            let start = (pane.y + y) as usize * pane.stride + 4 * (pane.x + x0) as usize;
            let end = start + 4 * (x1 - x0) as usize;
            let Some(row) = pane.pixels.get_mut(start..end) else {
                continue;
            };
            for p in row.chunks_exact_mut(4) {
                p[0] = DIM[usize::from(p[0])];
                p[1] = DIM[usize::from(p[1])];
                p[2] = DIM[usize::from(p[2])];
            }
        }
        let Some(font) = self.font.clone() else { return };
        let scaled = font.as_scaled(self.scale);
        let pad = self.pad() as f32;
        let line_h = self.line_height();
        for (row, line) in lines.iter().enumerate() {
            let baseline = (y0 as f32 + pad + scaled.ascent() + row as f32 * line_h).round() as i32;
            let mut pen = x0 as f32 + pad;
            let mut previous = None;
            for c in line.chars() {
                let id = scaled.glyph_id(c);
                if let Some(p) = previous {
                    pen += scaled.kern(p, id);
                }
                previous = Some(id);
                let whole = pen.floor();
                let sub = ((pen - whole) * SUBPIXEL) as u8;
                pen += scaled.h_advance(id);
                let Some(bitmap) = self.bitmap(&font, id, sub) else {
                    continue;
                };
                blit(
                    pane,
                    bitmap,
                    whole as i32 + bitmap.dx,
                    baseline + bitmap.dy,
                    (x1, y1),
                    rgb,
                );
            }
        }
    }

    /// The bitmap of glyph `id` at sub-pixel offset `sub` / [`SUBPIXEL`] (`None`: no ink).
    fn bitmap(&mut self, font: &FontRef<'static>, id: GlyphId, sub: u8) -> Option<&Bitmap> {
        if self.cache.len() >= MAX_CACHED && !self.cache.contains_key(&(id, sub)) {
            self.cache.clear();
        }
        let scale = self.scale;
        self.cache
            .entry((id, sub))
            .or_insert_with(|| {
                let glyph = id.with_scale_and_position(scale, point(f32::from(sub) / SUBPIXEL, 0.0));
                let outlined = font.outline_glyph(glyph)?;
                let bounds = outlined.px_bounds();
                let (width, height) = (bounds.width() as u32, bounds.height() as u32);
                let mut coverage = vec![0u8; width as usize * height as usize];
                outlined.draw(|x, y, c| {
                    if let Some(v) = coverage.get_mut(y as usize * width as usize + x as usize) {
                        *v = (c.clamp(0.0, 1.0) * 255.0).round() as u8;
                    }
                });
                Some(Bitmap {
                    dx: bounds.min.x as i32,
                    dy: bounds.min.y as i32,
                    width,
                    coverage,
                })
            })
            .as_ref()
    }
}

/// Blends `bitmap` in `rgb` into `pane` with its top-left at `(left, top)` (pane
/// coordinates), clipped to the pane and to `(x1, y1)`.
fn blit(pane: &mut Pane<'_>, bitmap: &Bitmap, left: i32, top: i32, (x1, y1): (u32, u32), rgb: [u8; 3]) {
    let right = i64::from(x1.min(pane.width));
    let bottom = i64::from(y1.min(pane.height));
    let width = bitmap.width as usize;
    // The glyph's columns inside the pane: `gx0..gx1`.
    let gx0 = (-i64::from(left)).clamp(0, width as i64) as usize;
    let gx1 = (right - i64::from(left)).clamp(gx0 as i64, width as i64) as usize;
    if gx0 == gx1 {
        return;
    }
    for (gy, coverage) in bitmap.coverage.chunks_exact(width).enumerate() {
        let y = i64::from(top) + gy as i64;
        if y < 0 || y >= bottom {
            continue;
        }
        let start = (u64::from(pane.y) + y as u64) as usize * pane.stride
            + 4 * (pane.x as usize + (i64::from(left) + gx0 as i64) as usize);
        let Some(row) = pane.pixels.get_mut(start..start + 4 * (gx1 - gx0)) else {
            continue;
        };
        for (p, &c) in row.chunks_exact_mut(4).zip(&coverage[gx0..gx1]) {
            if c == 0 {
                continue;
            }
            let c = u32::from(c);
            for (v, &t) in p[..3].iter_mut().zip(&rgb) {
                // v + (t - v) * c / 255, rounded (for white: v + (255 - v) * c / 255).
                let v32 = u32::from(*v);
                *v = ((v32 * (255 - c) + u32::from(t) * c + 127) / 255) as u8;
            }
        }
    }
}

/// Draws `lines` top-left on a whole image (an [`Overlay`] for its size).
#[cfg(test)]
pub(crate) fn draw_overlay(image: &mut image::RgbaImage, lines: &[String]) {
    let (width, height) = image.dimensions();
    let mut overlay = Overlay::new(width, height);
    let mut pane = Pane {
        stride: 4 * width as usize,
        pixels: image,
        x: 0,
        y: 0,
        width,
        height,
    };
    overlay.draw(&mut pane, lines);
}

#[cfg(test)]
mod tests {
    use image::RgbaImage;

    use super::*;

    /// Rows of `image` where some pixel differs from `background`.
    fn inked_rows(image: &RgbaImage, background: [u8; 4]) -> Vec<u32> {
        (0..image.height())
            .filter(|&y| (0..image.width()).any(|x| image.get_pixel(x, y).0 != background))
            .collect()
    }

    #[test]
    fn the_font_parses_and_every_printable_character_but_space_has_ink() {
        let font = font().expect("the embedded font parses");
        let mut overlay = Overlay::new(1280, 720);
        for c in (33u8..=126).map(char::from) {
            let id = font.glyph_id(c);
            assert_ne!(id, GlyphId(0), "{c:?} is not in the font");
            let bitmap = overlay.bitmap(&font, id, 0).expect("ink");
            assert!(bitmap.coverage.iter().any(|&v| v > 128), "{c:?} has no solid ink");
        }
        assert!(overlay.bitmap(&font, font.glyph_id(' '), 0).is_none());
        // Characters the font lacks draw its placeholder box, without panicking.
        let mut image = RgbaImage::new(64, 32);
        draw_overlay(&mut image, &["\u{10ffff}\u{7}".to_string()]);
    }

    #[test]
    fn overlay_stays_inside_its_rectangle() {
        for (w, h) in [(200, 100), (427, 360), (640, 720), (1280, 720), (24, 12)] {
            let background = [100, 150, 200, 255];
            let mut image = RgbaImage::from_pixel(w, h, image::Rgba(background));
            let lines = vec!["t = 1.25 s  Wg|".to_string(), "Wind 3 m/s from 270 deg".to_string()];
            draw_overlay(&mut image, &lines);
            let (x0, y0, x1, y1) = Overlay::new(w, h).rect(&lines, w, h).unwrap();
            let mut white = 0;
            for (x, y, p) in image.enumerate_pixels() {
                let inside = (x0..x1).contains(&x) && (y0..y1).contains(&y);
                if !inside {
                    assert_eq!(p.0, background, "{w}x{h}: pixel ({x}, {y}) changed");
                } else if p.0[0] > 160 {
                    // Brighter than the box (red 40) and the background (100): text.
                    white += 1;
                }
            }
            if h >= 100 {
                assert!(white > 40, "{w}x{h}: only {white} text pixels");
            }
        }
        assert!(Overlay::new(200, 100).rect(&[], 200, 100).is_none());
        assert!(Overlay::new(200, 100).rect(&[String::new()], 200, 100).is_none());
    }

    #[test]
    fn the_overlay_draws_inside_its_pane_only() {
        let background = [10, 20, 30, 255];
        let mut image = RgbaImage::from_pixel(300, 200, image::Rgba(background));
        let stride = 4 * 300;
        let mut pane = Pane {
            pixels: &mut image,
            stride,
            x: 100,
            y: 50,
            width: 60,
            height: 40,
        };
        Overlay::new(60, 40).draw(&mut pane, &["a line far too long for the pane".to_string()]);
        let mut changed = 0;
        for (x, y, p) in image.enumerate_pixels() {
            if p.0 != background {
                changed += 1;
                assert!((100..160).contains(&x) && (50..90).contains(&y), "({x}, {y})");
            }
        }
        assert!(changed > 100);
    }

    #[test]
    fn glyph_height_scales_with_the_frame_height() {
        let background = [0, 0, 0, 255];
        let mut heights = Vec::new();
        for h in [180, 360, 720, 1080] {
            let mut image = RgbaImage::from_pixel(1920, h, image::Rgba(background));
            draw_overlay(&mut image, &["H".to_string()]);
            // The box is dark on black: only the glyph changes pixels.
            let rows = inked_rows(&image, background);
            let ink = rows.last().unwrap() - rows.first().unwrap() + 1;
            // DejaVu Sans's capitals are 1493 units tall, ascent plus descent 2384.
            let expected = 1493.0 / 2384.0 * text_px(1920, h);
            assert!(
                (f64::from(ink) - f64::from(expected)).abs() <= 1.5,
                "{h}: {ink} rows, expected {expected}"
            );
            heights.push(ink);
        }
        assert!(heights.windows(2).all(|w| w[0] < w[1]), "{heights:?}");
        assert!(heights[2] >= 16, "720p text is {} px tall", heights[2]);
        // A 3 x 2 grid of 1280x720: capitals at least 10 px tall (the bitmap font had 7).
        assert!(1493.0 / 2384.0 * text_px(426, 360) >= 10.0);
        // The text's width follows the pane's when the pane is narrow.
        assert!(text_px(427, 720) < text_px(1280, 720));
    }
}
