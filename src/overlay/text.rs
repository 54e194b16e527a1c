//! The overlay's text: DejaVu Sans, embedded from the `dejavu` crate (its licence is
//! LICENSE-DejaVu.txt beside this file), drawn by imageproc's `draw_text_mut`, which blends each
//! pixel towards the colour by its ab_glyph coverage c in [0, 1] (new = old (1 - c) + colour c).
//!
//! A text is placed by its origin, the top-left corner of its layout box: the box's top is the
//! font's ascent line, `size_px` above the descent line (ab_glyph's `PxScale`), and its left is the
//! pen's start. The ink box, the pixels the glyphs may touch, is measured with the same glyph layout
//! as imageproc's (each glyph at the pen, the pen moved by the advance plus the kerning), so that
//! boxes drawn around labels fit what is drawn in them.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use image::{Rgb, RgbImage};
use std::sync::OnceLock;

/// The font, parsed once. Parsing the embedded file cannot fail unless the file is broken, which
/// a test rules out; without a font no text is drawn and every text measures zero.
fn font() -> Option<&'static FontRef<'static>> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(dejavu::sans::regular()).ok())
        .as_ref()
}

/// A text box relative to the text's origin, px: `x0..x1` by `y0..y1`, end exclusive.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Extent {
    pub x0: i64,
    pub y0: i64,
    pub x1: i64,
    pub y1: i64,
}

/// Calls `glyph_box` with the pixel bounds of each glyph that has an outline, laid out as
/// imageproc's `draw_text_mut` lays them out; returns the pen's final position, px.
fn layout(text: &str, size_px: f32, mut glyph_box: impl FnMut(ab_glyph::Rect)) -> f32 {
    let Some(font) = font() else {
        return 0.0;
    };
    let scale = PxScale::from(size_px);
    let scaled = font.as_scaled(scale);
    let mut pen_px = 0.0;
    let mut previous = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        let glyph = id.with_scale_and_position(scale, point(pen_px, scaled.ascent()));
        pen_px += scaled.h_advance(id);
        if let Some(outlined) = font.outline_glyph(glyph) {
            if let Some(previous) = previous {
                pen_px += scaled.kern(id, previous);
            }
            previous = Some(id);
            glyph_box(outlined.px_bounds());
        }
    }
    pen_px
}

/// Advance width and line height of `text` at `size_px`, px, rounded up.
pub fn layout_px(text: &str, size_px: f32) -> (i64, i64) {
    let advance_px = layout(text, size_px, |_| {});
    let height_px = font().map_or(0.0, |f| f.as_scaled(PxScale::from(size_px)).height());
    (advance_px.ceil() as i64, height_px.ceil() as i64)
}

/// The pixels the glyphs of `text` may touch, relative to its origin; empty for a text without
/// ink (spaces only, or nothing).
pub fn ink(text: &str, size_px: f32) -> Extent {
    let mut bounds: Option<Extent> = None;
    layout(text, size_px, |r| {
        let (x0, y0, x1, y1) = (
            r.min.x.floor() as i64,
            r.min.y.floor() as i64,
            r.max.x.ceil() as i64,
            r.max.y.ceil() as i64,
        );
        bounds = Some(bounds.map_or(Extent { x0, y0, x1, y1 }, |b| Extent {
            x0: b.x0.min(x0),
            y0: b.y0.min(y0),
            x1: b.x1.max(x1),
            y1: b.y1.max(y1),
        }));
    });
    bounds.unwrap_or_default()
}

/// Coordinates beyond this, px, are off any picture: such a text is not drawn (imageproc adds the
/// glyph offsets in `i32`).
const FAR_PX: i64 = 1 << 24;

/// Draws `text` in `colour` with its origin at pixel (x, y); what falls outside the picture is
/// clipped.
pub fn draw(picture: &mut RgbImage, x: i64, y: i64, text: &str, size_px: f32, colour: Rgb<u8>) {
    let Some(font) = font() else {
        return;
    };
    if x.abs() > FAR_PX || y.abs() > FAR_PX || !(size_px.is_finite() && size_px > 0.0) {
        return;
    }
    imageproc::drawing::draw_text_mut(picture, colour, x as i32, y as i32, size_px, font, text);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_font_parses_and_has_the_digits_and_letters() {
        let font = font();
        assert!(font.is_some(), "DejaVu Sans parses");
        let Some(font) = font else { return };
        for c in "0123456789abcdefghijklmnopqrstuvwxyz!+-,".chars() {
            assert_ne!(font.glyph_id(c).0, 0, "{c:?} has a glyph");
        }
    }

    #[test]
    fn the_ink_box_holds_every_drawn_pixel_and_touches_each_side() {
        for (text, size_px) in [("1", 13.0), ("best grasps", 13.0), ("2-4", 26.0), ("Wg", 40.0)] {
            let (w, h) = layout_px(text, size_px);
            let mut picture = RgbImage::new(w as u32 + 20, h as u32 + 20);
            draw(&mut picture, 10, 10, text, size_px, Rgb([255, 255, 255]));
            let e = ink(text, size_px);
            let inked: Vec<(i64, i64)> = picture
                .enumerate_pixels()
                .filter(|(_, _, p)| p.0[0] > 0)
                .map(|(x, y, _)| (i64::from(x) - 10, i64::from(y) - 10))
                .collect();
            assert!(!inked.is_empty(), "{text}");
            assert!(
                inked
                    .iter()
                    .all(|&(x, y)| (e.x0..e.x1).contains(&x) && (e.y0..e.y1).contains(&y)),
                "{text}: ink outside {e:?}"
            );
            // Coverage may be faint in the box's outermost pixels, never absent a whole pixel in.
            assert!(inked.iter().any(|&(x, _)| x <= e.x0 + 1), "{text}: left side");
            assert!(inked.iter().any(|&(x, _)| x >= e.x1 - 2), "{text}: right side");
            assert!(inked.iter().any(|&(_, y)| y <= e.y0 + 1), "{text}: top side");
            assert!(inked.iter().any(|&(_, y)| y >= e.y1 - 2), "{text}: bottom side");
        }
    }

    #[test]
    fn text_far_outside_the_picture_or_of_no_size_draws_nothing() {
        let mut picture = RgbImage::new(8, 8);
        draw(&mut picture, i64::MAX / 2, -5, "12", 13.0, Rgb([255, 0, 0]));
        draw(&mut picture, 0, 0, "12", f32::NAN, Rgb([255, 0, 0]));
        draw(&mut picture, -1000, 2, "12", 13.0, Rgb([255, 0, 0]));
        assert!(picture.pixels().all(|p| p.0 == [0, 0, 0]));
        assert_eq!(ink("  ", 13.0), Extent::default());
    }
}
