//! Drawing primitives of the overlay: anti-aliased strokes and markers in the image frame, and text
//! (see [`super::text`]).
//!
//! Shapes are given in the continuous image frame (pixel (i, j) covers [i, i+1] x [j, j+1]). A shape is
//! a skeleton (a segment, a point) swollen by a radius r; pixel (i, j) is blended with coverage
//! clamp(r + 0.5 - d, 0, 1), d being the distance from the pixel centre (i + 0.5, j + 0.5) to the
//! skeleton. That one-pixel ramp approximates area coverage well for shapes at least a pixel wide, and
//! places a shape drawn at a vertex (a pixel corner) symmetrically over the four pixels around it.
//! Everything is clipped to the picture: coordinates far outside it, or not finite, draw nothing.
//! These shapes stay hand-written: imageproc's drawing module has 1 px lines between integer end
//! points (Wu) and discs at integer centres without anti-aliasing, not the sub-pixel, wide or
//! translucent shapes drawn here (its 1 px line and r = 3 disc differ from ours in 84,262 and 3,200
//! pixels of 640x480 at 0.15x and 0.32x our time: another picture, not a faster same one); an opaque
//! rectangle is imageproc's, identical to ours at 0.09x the time (`cargo bench --bench pipeline`).

use crate::geometry::Point2;
use image::{Rgb, RgbImage};

/// Sizes that scale with the picture, so that a plan reads the same on a thumbnail and a 4K frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Style {
    /// Width of the thinnest stroke (the contour), px: max(1, min(w, h) / 300).
    pub line_width_px: f64,
    /// Magnification of the text and of the legend's spacing: 2 when the short side has at least
    /// 960 px, else 1.
    pub font_scale: u32,
}

impl Style {
    pub fn for_picture(width: u32, height: u32) -> Self {
        let short_side_px = width.min(height);
        Self {
            line_width_px: (f64::from(short_side_px) / 300.0).floor().max(1.0),
            font_scale: if short_side_px >= 960 { 2 } else { 1 },
        }
    }

    /// Size of the text, px (ascent line to descent line): [`TEXT_PX`] times the font scale.
    pub fn text_px(&self) -> f32 {
        TEXT_PX * self.font_scale as f32
    }

    /// Width of a stroke `weight` times the thinnest one, px.
    pub fn stroke_px(&self, weight: f64) -> f64 {
        self.line_width_px * weight
    }

    /// Radius of the dot marking a convex vertex, px.
    pub fn dot_radius_px(&self) -> f64 {
        0.5 + self.line_width_px
    }

    /// Half the side of the square marking a reflex vertex, px.
    pub fn square_half_side_px(&self) -> f64 {
        1.0 + self.line_width_px
    }

    /// Length of each arm of the centre-of-mass cross, from its centre, px.
    pub fn cross_arm_px(&self) -> f64 {
        3.0 + 3.0 * self.line_width_px
    }

    /// Width of the strokes of the centre-of-mass cross, px.
    pub fn cross_width_px(&self) -> f64 {
        2.0 * self.line_width_px
    }

    /// Extra width of the dark halo around strokes and markers, px (half of it on each side).
    pub fn halo_px(&self) -> f64 {
        2.0
    }
}

/// Size of the text at font scale 1, px: digits and capitals about 9 px high, readable on a
/// thumbnail without hiding much of it.
pub const TEXT_PX: f32 = 13.0;

/// Opacity of the dark halo drawn under strokes and markers.
const HALO_ALPHA: f64 = 0.75;

/// An axis-aligned pixel rectangle, `x0..x1` by `y0..y1` (end exclusive), possibly outside the picture.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelRect {
    pub x0: i64,
    pub y0: i64,
    pub x1: i64,
    pub y1: i64,
}

impl PixelRect {
    // Saturating arithmetic: rectangles built from far-off coordinates must not overflow.
    pub fn new(x0: i64, y0: i64, width: i64, height: i64) -> Self {
        Self {
            x0,
            y0,
            x1: x0.saturating_add(width.max(0)),
            y1: y0.saturating_add(height.max(0)),
        }
    }

    pub fn width(&self) -> i64 {
        self.x1.saturating_sub(self.x0).max(0)
    }

    pub fn height(&self) -> i64 {
        self.y1.saturating_sub(self.y0).max(0)
    }

    pub fn intersection(&self, o: &Self) -> Self {
        let (x0, y0) = (self.x0.max(o.x0), self.y0.max(o.y0));
        Self {
            x0,
            y0,
            x1: self.x1.min(o.x1).max(x0),
            y1: self.y1.min(o.y1).max(y0),
        }
    }

    pub fn area(&self) -> i64 {
        self.width().saturating_mul(self.height())
    }

    pub fn overlaps(&self, o: &Self) -> bool {
        self.intersection(o).area() > 0
    }

    pub fn centre(&self) -> Point2 {
        Point2::new(
            (self.x0 as f64 + self.x1 as f64) / 2.0,
            (self.y0 as f64 + self.y1 as f64) / 2.0,
        )
    }

    /// The same rectangle moved (not resized) as little as possible to lie inside a `width` x
    /// `height` picture; one larger than the picture is aligned with its top-left corner.
    pub fn shifted_inside(&self, width: u32, height: u32) -> Self {
        let x0 = self.x0.min(i64::from(width) - self.width()).max(0);
        let y0 = self.y0.min(i64::from(height) - self.height()).max(0);
        Self::new(x0, y0, self.width(), self.height())
    }
}

/// Advance width and line height of `text` at `size_px`, px.
pub fn text_size_px(text: &str, size_px: f32) -> (i64, i64) {
    super::text::layout_px(text, size_px)
}

/// The pixels `text` at `size_px` may touch, relative to its origin (the top-left corner of its
/// layout box).
pub fn text_ink(text: &str, size_px: f32) -> PixelRect {
    let e = super::text::ink(text, size_px);
    PixelRect {
        x0: e.x0,
        y0: e.y0,
        x1: e.x1,
        y1: e.y1,
    }
}

/// The picture being drawn on, with the sizes that go with it.
pub struct Canvas {
    picture: RgbImage,
    pub style: Style,
    /// Boxes of the text labels drawn so far, so that later labels can keep off them.
    pub labels: Vec<PixelRect>,
}

impl Canvas {
    /// A canvas with the sizes for `picture`'s own size.
    pub fn new(picture: RgbImage) -> Self {
        let style = Style::for_picture(picture.width(), picture.height());
        Self::with_style(picture, style)
    }

    /// A canvas with the sizes of another picture (the legend's panel draws as the plan did).
    pub fn with_style(picture: RgbImage, style: Style) -> Self {
        Self {
            picture,
            style,
            labels: Vec::new(),
        }
    }

    pub fn width(&self) -> u32 {
        self.picture.width()
    }

    pub fn height(&self) -> u32 {
        self.picture.height()
    }

    pub fn picture(&self) -> &RgbImage {
        &self.picture
    }

    pub fn into_picture(self) -> RgbImage {
        self.picture
    }

    /// Mixes `colour` into pixel (x, y) with opacity `alpha` in [0, 1]; outside the picture, nothing.
    pub fn blend(&mut self, x: i64, y: i64, colour: Rgb<u8>, alpha: f64) {
        if x < 0 || y < 0 || x >= i64::from(self.width()) || y >= i64::from(self.height()) {
            return;
        }
        let alpha = if alpha.is_finite() {
            alpha.clamp(0.0, 1.0)
        } else {
            0.0
        };
        if alpha <= 0.0 {
            return;
        }
        let pixel = self.picture.get_pixel_mut(x as u32, y as u32);
        for (old, new) in pixel.0.iter_mut().zip(colour.0) {
            let mixed = f64::from(new) * alpha + f64::from(*old) * (1.0 - alpha);
            *old = mixed.round().clamp(0.0, 255.0) as u8;
        }
    }

    /// Column or row range of pixels whose centres lie in [lo, hi], clipped to `0..size`.
    fn pixel_range(lo: f64, hi: f64, size: u32) -> std::ops::Range<i64> {
        let size = i64::from(size);
        let first = (lo - 0.5).ceil().clamp(0.0, size as f64) as i64;
        let last = ((hi - 0.5).floor() + 1.0).clamp(0.0, size as f64) as i64;
        first..last.max(first)
    }

    /// Paints the segment `a`-`b` swollen to `width_px` (round caps) with opacity `alpha`.
    pub fn stroke(&mut self, a: Point2, b: Point2, width_px: f64, colour: Rgb<u8>, alpha: f64) {
        if !(a.is_finite() && b.is_finite() && width_px.is_finite() && width_px > 0.0) {
            return;
        }
        let radius_px = width_px / 2.0;
        let reach_px = radius_px + 0.5;
        let d = b - a;
        let rows = Self::pixel_range(a.y.min(b.y) - reach_px, a.y.max(b.y) + reach_px, self.height());
        for j in rows {
            let yc = j as f64 + 0.5;
            // Only skeleton points within reach vertically can cover this row: s in [lo, hi].
            let (lo, hi) = if d.y.abs() < 1e-12 {
                (0.0, 1.0)
            } else {
                let s1 = (yc - reach_px - a.y) / d.y;
                let s2 = (yc + reach_px - a.y) / d.y;
                (s1.min(s2).max(0.0), s1.max(s2).min(1.0))
            };
            if lo > hi {
                continue;
            }
            let (xa, xb) = (a.x + lo * d.x, a.x + hi * d.x);
            for i in Self::pixel_range(xa.min(xb) - reach_px, xa.max(xb) + reach_px, self.width()) {
                let p = Point2::new(i as f64 + 0.5, yc);
                let dist_px = crate::geometry::distance_to_segment(p, a, b);
                let coverage = (radius_px + 0.5 - dist_px).clamp(0.0, 1.0);
                if coverage > 0.0 {
                    self.blend(i, j, colour, coverage * alpha);
                }
            }
        }
    }

    /// A stroke over a slightly wider dark halo, so that it reads on any background.
    pub fn stroke_haloed(&mut self, a: Point2, b: Point2, width_px: f64, colour: Rgb<u8>) {
        self.stroke(
            a,
            b,
            width_px + self.style.halo_px(),
            super::palette::BLACK,
            HALO_ALPHA,
        );
        self.stroke(a, b, width_px, colour, 1.0);
    }

    /// A closed polygon with a halo; all halos go first so that none crosses a neighbour's colour.
    pub fn polygon_haloed(&mut self, vertices: &[Point2], width_px: f64, colour: Rgb<u8>) {
        let n = vertices.len();
        let edges = (0..n).map(|i| (vertices[i], vertices[(i + 1) % n]));
        let halo_px = width_px + self.style.halo_px();
        for (a, b) in edges.clone() {
            self.stroke(a, b, halo_px, super::palette::BLACK, HALO_ALPHA);
        }
        for (a, b) in edges {
            self.stroke(a, b, width_px, colour, 1.0);
        }
    }

    /// The part of the segment `a`-`b` within `margin_px` of the picture, as fractions `[t0, t1]` of
    /// the way from `a` to `b` (Liang-Barsky clipping), or `None` when none of it is.
    pub fn clip_to_picture(&self, a: Point2, b: Point2, margin_px: f64) -> Option<(f64, f64)> {
        if !(a.is_finite() && b.is_finite() && margin_px.is_finite()) {
            return None;
        }
        let d = b - a;
        let (w, h) = (f64::from(self.width()), f64::from(self.height()));
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        // Each side as p t <= q: the point a + t d stays on the picture's side of it.
        let sides = [
            (-d.x, a.x + margin_px),
            (d.x, w + margin_px - a.x),
            (-d.y, a.y + margin_px),
            (d.y, h + margin_px - a.y),
        ];
        for (p, q) in sides {
            if p == 0.0 {
                if q < 0.0 {
                    return None;
                }
            } else if p < 0.0 {
                t0 = t0.max(q / p);
            } else {
                t1 = t1.min(q / p);
            }
        }
        (t0 <= t1).then_some((t0, t1))
    }

    /// The segment `a`-`b` as dashes `dash_px` long with `gap_px` between them, the first dash
    /// starting at `a`; only the dashes on the picture are drawn, so `b` may be far away.
    #[allow(clippy::too_many_arguments)]
    pub fn dashed(
        &mut self,
        a: Point2,
        b: Point2,
        width_px: f64,
        dash_px: f64,
        gap_px: f64,
        colour: Rgb<u8>,
        alpha: f64,
    ) {
        let length_px = a.distance(b);
        let period_px = dash_px + gap_px;
        if !(length_px.is_finite() && length_px > 0.0 && dash_px > 0.0 && gap_px >= 0.0) {
            return;
        }
        let Some((t0, t1)) = self.clip_to_picture(a, b, width_px) else {
            return;
        };
        let u = (b - a) / length_px;
        let (shown_from_px, shown_to_px) = (t0 * length_px, t1 * length_px);
        let mut k = (shown_from_px / period_px).floor();
        while k * period_px < shown_to_px {
            let from_px = (k * period_px).max(shown_from_px);
            let to_px = (k * period_px + dash_px).min(shown_to_px);
            if from_px < to_px {
                self.stroke(a + u * from_px, a + u * to_px, width_px, colour, alpha);
            }
            k += 1.0;
        }
    }

    /// [`Canvas::stroke`] of only the part of `a`-`b` on the picture, so that `b` may be far away.
    pub fn stroke_clipped(&mut self, a: Point2, b: Point2, width_px: f64, colour: Rgb<u8>, alpha: f64) {
        if let Some((t0, t1)) = self.clip_to_picture(a, b, width_px) {
            let d = b - a;
            self.stroke(a + d * t0, a + d * t1, width_px, colour, alpha);
        }
    }

    /// The filled triangle `a`, `b`, `c` (either orientation), anti-aliased like the other shapes:
    /// a pixel's coverage is 0.5 plus its centre's signed distance inside the nearest edge line.
    pub fn triangle(&mut self, a: Point2, b: Point2, c: Point2, colour: Rgb<u8>, alpha: f64) {
        if !(a.is_finite() && b.is_finite() && c.is_finite()) {
            return;
        }
        let orientation = (b - a).cross(c - a);
        if orientation == 0.0 {
            return;
        }
        let sign = orientation.signum();
        let edges = [(a, b), (b, c), (c, a)];
        let inside_px = move |p: Point2| {
            edges
                .iter()
                .map(|&(u, v)| {
                    let length = u.distance(v);
                    if length > 0.0 {
                        sign * (v - u).cross(p - u) / length
                    } else {
                        0.0
                    }
                })
                .fold(f64::INFINITY, f64::min)
        };
        let (lo, hi) = (
            Point2::new(a.x.min(b.x).min(c.x), a.y.min(b.y).min(c.y)),
            Point2::new(a.x.max(b.x).max(c.x), a.y.max(b.y).max(c.y)),
        );
        let centre = (lo + hi) / 2.0;
        let reach_px = (hi.x - lo.x).max(hi.y - lo.y) / 2.0 + 1.0;
        self.paint_around(centre, reach_px, colour, alpha, |p| inside_px(p) + 0.5);
    }

    /// Paints every pixel whose centre p has `coverage(p) > 0` within `reach_px` of `centre`.
    fn paint_around(
        &mut self,
        centre: Point2,
        reach_px: f64,
        colour: Rgb<u8>,
        alpha: f64,
        coverage: impl Fn(Point2) -> f64,
    ) {
        if !(centre.is_finite() && reach_px.is_finite()) {
            return;
        }
        let rows = Self::pixel_range(centre.y - reach_px, centre.y + reach_px, self.height());
        let columns = Self::pixel_range(centre.x - reach_px, centre.x + reach_px, self.width());
        for j in rows {
            for i in columns.clone() {
                let c = coverage(Point2::new(i as f64 + 0.5, j as f64 + 0.5)).clamp(0.0, 1.0);
                if c > 0.0 {
                    self.blend(i, j, colour, c * alpha);
                }
            }
        }
    }

    pub fn disc(&mut self, centre: Point2, radius_px: f64, colour: Rgb<u8>, alpha: f64) {
        self.paint_around(centre, radius_px + 0.5, colour, alpha, |p| {
            radius_px + 0.5 - p.distance(centre)
        });
    }

    pub fn disc_haloed(&mut self, centre: Point2, radius_px: f64, colour: Rgb<u8>) {
        let halo_radius_px = radius_px + self.style.halo_px() / 2.0;
        self.disc(centre, halo_radius_px, super::palette::BLACK, HALO_ALPHA);
        self.disc(centre, radius_px, colour, 1.0);
    }

    /// An axis-aligned filled square of half side `half_side_px` (distance is the max norm).
    pub fn square(&mut self, centre: Point2, half_side_px: f64, colour: Rgb<u8>, alpha: f64) {
        self.paint_around(centre, half_side_px + 0.5, colour, alpha, |p| {
            half_side_px + 0.5 - (p.x - centre.x).abs().max((p.y - centre.y).abs())
        });
    }

    pub fn square_haloed(&mut self, centre: Point2, half_side_px: f64, colour: Rgb<u8>) {
        let halo_half_side_px = half_side_px + self.style.halo_px() / 2.0;
        self.square(centre, halo_half_side_px, super::palette::BLACK, HALO_ALPHA);
        self.square(centre, half_side_px, colour, 1.0);
    }

    /// A "+" of two strokes, arms `arm_px` long from the centre, with a halo.
    pub fn cross_haloed(&mut self, centre: Point2, arm_px: f64, width_px: f64, colour: Rgb<u8>) {
        let (h, v) = (Point2::new(arm_px, 0.0), Point2::new(0.0, arm_px));
        let halo_px = width_px + self.style.halo_px();
        for (a, b) in [(centre - h, centre + h), (centre - v, centre + v)] {
            self.stroke(a, b, halo_px, super::palette::BLACK, HALO_ALPHA);
        }
        for (a, b) in [(centre - h, centre + h), (centre - v, centre + v)] {
            self.stroke(a, b, width_px, colour, 1.0);
        }
    }

    /// Mixes `colour` into every pixel of `rect` (clipped) with opacity `alpha`. An opaque fill is
    /// imageproc's `draw_filled_rect_mut`: the same pixels, about 11x faster (BENCHMARKS.md).
    pub fn shade(&mut self, rect: PixelRect, colour: Rgb<u8>, alpha: f64) {
        let picture = PixelRect::new(0, 0, i64::from(self.width()), i64::from(self.height()));
        let r = rect.intersection(&picture);
        if r.width() == 0 || r.height() == 0 {
            return;
        }
        if alpha.is_finite() && alpha >= 1.0 {
            // Clipped to the picture, so every coordinate and size fits in i32 and u32.
            let at = imageproc::rect::Rect::at(r.x0 as i32, r.y0 as i32)
                .of_size(r.width() as u32, r.height() as u32);
            imageproc::drawing::draw_filled_rect_mut(&mut self.picture, at, colour);
            return;
        }
        for y in r.y0..r.y1 {
            for x in r.x0..r.x1 {
                self.blend(x, y, colour, alpha);
            }
        }
    }

    /// Draws `text` at `size_px` with its origin (the top-left corner of its layout box) at pixel
    /// (x, y), anti-aliased.
    pub fn text(&mut self, x: i64, y: i64, text: &str, size_px: f32, colour: Rgb<u8>) {
        super::text::draw(&mut self.picture, x, y, text, size_px, colour);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blank(width: u32, height: u32) -> Canvas {
        Canvas::new(RgbImage::new(width, height))
    }

    #[test]
    fn a_one_pixel_stroke_along_a_pixel_row_paints_that_row_fully() {
        let mut canvas = blank(10, 5);
        let white = Rgb([255, 255, 255]);
        canvas.stroke(Point2::new(2.0, 2.5), Point2::new(8.0, 2.5), 1.0, white, 1.0);
        let p = canvas.picture();
        assert_eq!(p.get_pixel(5, 2), &white);
        // Neighbouring rows are a full pixel from the skeleton: coverage 1 - 1 = 0.
        assert_eq!(p.get_pixel(5, 1), &Rgb([0, 0, 0]));
        assert_eq!(p.get_pixel(5, 3), &Rgb([0, 0, 0]));
    }

    #[test]
    fn a_disc_at_a_pixel_corner_covers_the_four_pixels_around_it_equally() {
        let mut canvas = blank(6, 6);
        canvas.disc(Point2::new(3.0, 3.0), 0.5, Rgb([200, 200, 200]), 1.0);
        let p = canvas.picture();
        let values = [p[(2, 2)].0[0], p[(3, 2)].0[0], p[(2, 3)].0[0], p[(3, 3)].0[0]];
        assert!(values.iter().all(|&v| v == values[0] && v > 0), "{values:?}");
    }

    #[test]
    fn shapes_far_outside_or_not_finite_draw_nothing_and_do_not_panic() {
        let mut canvas = blank(4, 4);
        let red = Rgb([255, 0, 0]);
        canvas.stroke(Point2::new(-1e18, 2.0), Point2::new(1e18, 2.0), 1e30, red, 1.0);
        canvas.stroke(Point2::new(f64::NAN, 0.0), Point2::new(1.0, 1.0), 3.0, red, 1.0);
        canvas.disc(Point2::new(-100.0, -100.0), 5.0, red, 1.0);
        canvas.text(-1000, i64::MAX / 2, "12", 39.0, red);
        let mut empty = blank(0, 0);
        empty.stroke(Point2::new(0.0, 0.0), Point2::new(5.0, 5.0), 2.0, red, 1.0);
        empty.shade(PixelRect::new(-5, -5, 20, 20), red, 0.5);
        // The first stroke crosses the whole picture, the rest stay outside it.
        assert_eq!(canvas.picture()[(0, 0)], red);
    }

    #[test]
    fn an_opaque_shade_paints_the_same_pixels_as_blending_each_at_full_opacity() {
        let colour = Rgb([86, 180, 233]);
        for rect in [
            PixelRect::new(3, 2, 20, 12),
            PixelRect::new(-5, 40, 30, 30),
            PixelRect::new(90, 0, 0, 9),
        ] {
            for alpha in [1.0, 2.5] {
                let (mut filled, mut blended) = (blank(100, 50), blank(100, 50));
                filled.shade(rect, colour, alpha);
                for y in rect.y0..rect.y1 {
                    for x in rect.x0..rect.x1 {
                        blended.blend(x, y, colour, alpha);
                    }
                }
                assert!(filled.picture() == blended.picture(), "{rect:?} at alpha {alpha}");
            }
        }
        let mut untouched = blank(10, 10);
        untouched.shade(PixelRect::new(0, 0, 10, 10), colour, f64::INFINITY);
        assert!(
            untouched.picture() == blank(10, 10).picture(),
            "a non-finite alpha draws nothing"
        );
    }

    #[test]
    fn text_is_drawn_inside_its_ink_box_with_fully_covered_pixels_in_its_colour() {
        let mut canvas = blank(40, 40);
        let white = Rgb([255, 255, 255]);
        canvas.text(5, 6, "17", 26.0, white);
        let ink = text_ink("17", 26.0);
        let p = canvas.picture();
        let mut full = 0;
        for (x, y, pixel) in p.enumerate_pixels() {
            let (x, y) = (i64::from(x) - 5, i64::from(y) - 6);
            let inside = (ink.x0..ink.x1).contains(&x) && (ink.y0..ink.y1).contains(&y);
            assert!(
                inside || pixel.0 == [0, 0, 0],
                "ink at ({x}, {y}) outside {ink:?}"
            );
            full += usize::from(*pixel == white);
        }
        // The stems of 1 and 7 at 26 px are over 2 px wide and 18 px high.
        assert!(full > 40, "{full} fully covered pixels");
    }

    #[test]
    fn a_rectangle_is_shifted_into_the_picture_without_changing_its_size() {
        let r = PixelRect::new(90, -5, 20, 10).shifted_inside(100, 50);
        assert_eq!(r, PixelRect::new(80, 0, 20, 10));
        let too_big = PixelRect::new(5, 5, 200, 10).shifted_inside(100, 50);
        assert_eq!(too_big, PixelRect::new(0, 5, 200, 10));
    }

    #[test]
    fn a_triangle_fills_its_inside_and_leaves_its_outside() {
        let mut canvas = blank(20, 20);
        let white = Rgb([255, 255, 255]);
        let (a, b, c) = (
            Point2::new(2.0, 2.0),
            Point2::new(18.0, 2.0),
            Point2::new(2.0, 18.0),
        );
        canvas.triangle(a, b, c, white, 1.0);
        let p = canvas.picture();
        assert_eq!(p[(5, 5)], white);
        // Pixel (15, 15) has its centre 9.5 px beyond the hypotenuse x + y = 20.
        assert_eq!(p[(15, 15)], Rgb([0, 0, 0]));
        // The other orientation paints the same pixels.
        let mut reversed = blank(20, 20);
        reversed.triangle(a, c, b, white, 1.0);
        assert_eq!(reversed.picture(), canvas.picture());
    }

    #[test]
    fn a_dashed_line_towards_a_far_point_draws_dashes_and_gaps_on_the_picture() {
        let mut canvas = blank(40, 5);
        let white = Rgb([255, 255, 255]);
        let (a, far) = (Point2::new(0.0, 2.5), Point2::new(1e9, 2.5));
        canvas.dashed(a, far, 1.0, 4.0, 4.0, white, 1.0);
        let row: Vec<bool> = (0..40).map(|x| canvas.picture()[(x, 2)] == white).collect();
        // Dashes cover [8k, 8k + 4]: pixels 8k..8k+3 lit, 8k+4..8k+7 dark.
        for (x, lit) in row.iter().enumerate() {
            assert_eq!(*lit, x % 8 < 4, "pixel {x}");
        }
        assert_eq!(canvas.clip_to_picture(a, far, 0.0).map(|(t0, _)| t0), Some(0.0));
        assert_eq!(
            canvas.clip_to_picture(Point2::new(-5.0, -5.0), Point2::new(-1.0, -9.0), 0.0),
            None
        );
    }

    #[test]
    fn line_width_grows_with_the_short_side() {
        assert_eq!(Style::for_picture(8, 8).line_width_px, 1.0);
        assert_eq!(Style::for_picture(1920, 1080).line_width_px, 3.0);
        assert_eq!(Style::for_picture(1920, 1080).font_scale, 2);
        assert_eq!(Style::for_picture(1920, 1080).text_px(), 2.0 * TEXT_PX);
        assert_eq!(Style::for_picture(200, 150).font_scale, 1);
    }
}
