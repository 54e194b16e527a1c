//! Test shapes for the whole crate: polygons placed in the image frame by a similarity transform,
//! rasterised by the pixel-centre rule, and proptest strategies over them.
//!
//! Rasterisation: pixel (i, j) is object iff its centre (i + 0.5, j + 0.5) lies inside the polygon
//! by the even-odd rule, decided exactly as [`crate::geometry::point_in_polygon`] decides it (same
//! crossing rule, same arithmetic), one scanline per pixel row. A polygon with integer corners and
//! axis-aligned sides therefore covers exactly its area in pixels, and any polygon's pixel area
//! approaches its true area as the scale grows.
//!
//! Model shapes are built around the origin with an extent of about 1 (or in the units given), all
//! counter-clockwise as displayed; a [`ShapePose`] scales, rotates and shifts them into an image,
//! and [`rasterize_with_margin`] sizes an image around the result.

use crate::geometry::{Point2, Vec2, point_in_polygon, signed_area_displayed};
use crate::mask::Mask;
use proptest::prelude::*;
use std::f64::consts::{PI, TAU};
use std::ops::RangeInclusive;

/// A similarity transform: scale about the origin, rotate, then translate by `offset`.
///
/// Positive `rotation_rad` turns counter-clockwise AS DISPLAYED (y down): (1, 0) rotated by 90
/// degrees becomes (0, -1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ShapePose {
    pub scale: f64,
    pub rotation_rad: f64,
    pub offset: Vec2,
}

impl ShapePose {
    pub fn apply(&self, p: Point2) -> Point2 {
        let (s, c) = self.rotation_rad.sin_cos();
        let q = p * self.scale;
        Vec2::new(c * q.x + s * q.y, -s * q.x + c * q.y) + self.offset
    }

    pub fn place(&self, shape: &[Point2]) -> Vec<Point2> {
        shape.iter().map(|&p| self.apply(p)).collect()
    }
}

/// `polygon` reordered, if needed, to run counter-clockwise as displayed.
pub(crate) fn ccw_as_displayed(polygon: &[Point2]) -> Vec<Point2> {
    let mut out = polygon.to_vec();
    if signed_area_displayed(&out) < 0.0 {
        out.reverse();
    }
    out
}

/// Axis-aligned rectangle centred on the origin, counter-clockwise as displayed from its top-left
/// corner: top-left, bottom-left, bottom-right, top-right.
pub(crate) fn rectangle(width: f64, height: f64) -> Vec<Point2> {
    let (hw, hh) = (0.5 * width, 0.5 * height);
    vec![
        Vec2::new(-hw, -hh),
        Vec2::new(-hw, hh),
        Vec2::new(hw, hh),
        Vec2::new(hw, -hh),
    ]
}

/// The triangle a, b, c, counter-clockwise as displayed.
pub(crate) fn triangle(a: Point2, b: Point2, c: Point2) -> Vec<Point2> {
    ccw_as_displayed(&[a, b, c])
}

/// An L: a vertical bar along the left side and a horizontal bar along the bottom, both
/// `thickness` wide, in a `width` x `height` box centred on the origin. Six vertices,
/// counter-clockwise as displayed from the top-left; the only reflex one is index 4, the inner
/// corner at (left + thickness, bottom - thickness).
pub(crate) fn l_shape(width: f64, height: f64, thickness: f64) -> Vec<Point2> {
    let (x0, y0) = (-0.5 * width, -0.5 * height);
    let (x1, y1) = (0.5 * width, 0.5 * height);
    vec![
        Vec2::new(x0, y0),
        Vec2::new(x0, y1),
        Vec2::new(x1, y1),
        Vec2::new(x1, y1 - thickness),
        Vec2::new(x0 + thickness, y1 - thickness),
        Vec2::new(x0 + thickness, y0),
    ]
}

/// Regular polygon with `sides` vertices on a circle of `radius` about the origin, the first on
/// the +x axis, counter-clockwise as displayed. Many sides make a disc.
pub(crate) fn regular_polygon(sides: usize, radius: f64) -> Vec<Point2> {
    let radii = vec![radius; sides];
    star(&radii)
}

/// Star-shaped polygon about the origin: vertex k at polar angle 2 pi k / K (counter-clockwise as
/// displayed from +x) and distance `radii[k]`. Positive radii make it simple.
pub(crate) fn star(radii: &[f64]) -> Vec<Point2> {
    let k_count = radii.len() as f64;
    radii
        .iter()
        .enumerate()
        .map(|(k, &r)| {
            let a = TAU * k as f64 / k_count;
            Vec2::new(r * a.cos(), -r * a.sin())
        })
        .collect()
}

/// Rasterise `polygon` (image coordinates) into a `width` x `height` mask by the pixel-centre,
/// even-odd rule of [`point_in_polygon`].
pub(crate) fn rasterize(polygon: &[Point2], width: u32, height: u32) -> Mask {
    let mut mask = Mask::new(width, height);
    let n = polygon.len();
    let mut crossings: Vec<f64> = Vec::new();
    for row in 0..height {
        let py = row as f64 + 0.5;
        crossings.clear();
        // Same pairing (a = vertex i, b = vertex i - 1) and formula as `point_in_polygon`, so both
        // agree bit for bit on which side of an edge a centre lies.
        let mut j = n.wrapping_sub(1);
        for i in 0..n {
            let (a, b) = (polygon[i], polygon[j]);
            if (a.y > py) != (b.y > py) {
                crossings.push(a.x + (py - a.y) * (b.x - a.x) / (b.y - a.y));
            }
            j = i;
        }
        crossings.sort_by(f64::total_cmp);
        // A centre px is inside iff an odd number of crossings x satisfy px < x; with an even
        // number of crossings that is px in [x_2k, x_2k+1) for some k.
        for pair in crossings.chunks_exact(2) {
            let first = (pair[0] - 0.5).ceil().max(0.0);
            let end = (pair[1] - 0.5).ceil().min(width as f64);
            let mut x = first;
            while x < end {
                mask.set(x as u32, row, true);
                x += 1.0;
            }
        }
    }
    mask
}

/// A disc: pixels whose centres are closer than `radius` to `centre`.
pub(crate) fn disc(centre: Point2, radius: f64, width: u32, height: u32) -> Mask {
    Mask::from_fn(width, height, |x, y| {
        Vec2::new(x as f64 + 0.5, y as f64 + 0.5).distance(centre) < radius
    })
}

/// A polygon rasterised into an image just large enough to hold it with a margin.
#[derive(Clone, Debug)]
pub(crate) struct Raster {
    pub mask: Mask,
    /// The polygon in the mask's coordinates (shifted by whole pixels, so its sub-pixel phase is
    /// kept).
    pub polygon: Vec<Point2>,
}

/// Shift `polygon` by whole pixels so that its bounding box starts `margin_px` pixels (plus its
/// sub-pixel phase) from the top-left corner, and rasterise it into an image with `margin_px` of
/// background on every side.
pub(crate) fn rasterize_with_margin(polygon: &[Point2], margin_px: u32) -> Raster {
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for p in polygon {
        x0 = x0.min(p.x);
        y0 = y0.min(p.y);
        x1 = x1.max(p.x);
        y1 = y1.max(p.y);
    }
    if polygon.is_empty() {
        return Raster {
            mask: Mask::new(2 * margin_px, 2 * margin_px),
            polygon: Vec::new(),
        };
    }
    let margin = margin_px as f64;
    let shift = Vec2::new(margin - x0.floor(), margin - y0.floor());
    let shifted: Vec<Point2> = polygon.iter().map(|&p| p + shift).collect();
    let width = ((x1 + shift.x).ceil() + margin) as u32;
    let height = ((y1 + shift.y).ceil() + margin) as u32;
    Raster {
        mask: rasterize(&shifted, width, height),
        polygon: shifted,
    }
}

/// Whether the closed polygon is simple: no two non-adjacent sides touch, and adjacent sides meet
/// only at their shared vertex. Quadratic; for tests.
pub(crate) fn is_simple(polygon: &[Point2]) -> bool {
    let n = polygon.len();
    if n < 3 {
        return false;
    }
    for i in 0..n {
        let (a, b) = (polygon[i], polygon[(i + 1) % n]);
        if a == b {
            return false;
        }
        for j in i + 1..n {
            let (c, d) = (polygon[j], polygon[(j + 1) % n]);
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            if adjacent {
                // Sharing one vertex is fine; folding back onto the other side is not.
                let (shared, other_i, other_j) = if j == i + 1 { (b, a, d) } else { (a, b, c) };
                let (u, v) = (other_i - shared, other_j - shared);
                if u.cross(v).abs() <= 1e-12 * u.norm() * v.norm() && u.dot(v) > 0.0 {
                    return false;
                }
            } else if segments_touch(a, b, c, d) {
                return false;
            }
        }
    }
    true
}

/// Whether the closed segments [a, b] and [c, d] share a point.
pub(crate) fn segments_touch(a: Point2, b: Point2, c: Point2, d: Point2) -> bool {
    let orient = |p: Point2, q: Point2, r: Point2| (q - p).cross(r - p);
    let on_segment = |p: Point2, q: Point2, r: Point2| {
        r.x >= p.x.min(q.x) && r.x <= p.x.max(q.x) && r.y >= p.y.min(q.y) && r.y <= p.y.max(q.y)
    };
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on_segment(c, d, a))
        || (d2 == 0.0 && on_segment(c, d, b))
        || (d3 == 0.0 && on_segment(a, b, c))
        || (d4 == 0.0 && on_segment(a, b, d))
}

/// Placements with a scale in `scale`, any rotation and any sub-pixel offset in [0, 1)^2.
pub(crate) fn arb_shape_pose(scale: RangeInclusive<f64>) -> impl Strategy<Value = ShapePose> {
    (scale, 0.0..TAU, 0.0..1.0f64, 0.0..1.0f64).prop_map(|(scale, rotation_rad, ox, oy)| ShapePose {
        scale,
        rotation_rad,
        offset: Vec2::new(ox, oy),
    })
}

/// Star-shaped polygons with a vertex count in `vertices`, radii in [min_radius, 1].
pub(crate) fn arb_star(
    vertices: RangeInclusive<usize>,
    min_radius: f64,
) -> impl Strategy<Value = Vec<Point2>> {
    vertices
        .prop_flat_map(move |k| proptest::collection::vec(min_radius..=1.0, k))
        .prop_map(|radii| star(&radii))
}

/// Triangles inscribed in the unit circle with every interior angle at least 20 degrees (each
/// angle is half the arc opposite it, and every arc is at least 0.7 rad).
pub(crate) fn arb_triangle() -> impl Strategy<Value = Vec<Point2>> {
    (0.0..TAU, 0.7..2.5f64, 0.7..2.5f64).prop_map(|(a0, g1, g2)| {
        let at = |a: f64| Vec2::new(a.cos(), -a.sin());
        triangle(at(a0), at(a0 + g1), at(a0 + g1 + g2))
    })
}

/// Any model shape of extent about 1: rectangles of aspect 1..4, triangles, L-shapes, discs (a
/// 96-gon), regular polygons of 3..12 sides, and stars of 3..12 vertices.
pub(crate) fn arb_unit_shape() -> impl Strategy<Value = Vec<Point2>> {
    prop_oneof![
        (0.25..=1.0f64).prop_map(|aspect| rectangle(1.0, aspect)),
        arb_triangle(),
        (0.6..=1.0f64, 0.2..=0.45f64).prop_map(|(aspect, t)| l_shape(1.0, aspect, t)),
        Just(regular_polygon(96, 0.5)),
        (3usize..=12).prop_map(|s| regular_polygon(s, 0.5)),
        arb_star(3..=12, 0.35),
    ]
}

/// A model shape from [`arb_unit_shape`] placed at a scale in `scale`.
pub(crate) fn arb_placed_shape(scale: RangeInclusive<f64>) -> impl Strategy<Value = Vec<Point2>> {
    (arb_unit_shape(), arb_shape_pose(scale)).prop_map(|(shape, placement)| placement.place(&shape))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rectangle_with_integer_corners_covers_exactly_its_area_in_pixels() {
        let placement = ShapePose {
            scale: 1.0,
            rotation_rad: 0.0,
            offset: Vec2::new(60.0, 50.0),
        };
        let mask = rasterize(&placement.place(&rectangle(100.0, 80.0)), 130, 100);
        assert_eq!(mask.count(), 8000);
        assert!(mask.get(10, 10) && mask.get(109, 89));
        assert!(!mask.get(9, 10) && !mask.get(110, 89) && !mask.get(10, 90));
    }

    #[test]
    fn rotation_is_counter_clockwise_as_displayed() {
        let p = ShapePose {
            scale: 2.0,
            rotation_rad: PI / 2.0,
            offset: Vec2::new(1.0, 1.0),
        }
        .apply(Vec2::new(1.0, 0.0));
        // (1, 0) scaled to (2, 0), turned to (0, -2) (up on screen), then shifted; tolerance 1e-12.
        assert!((p.x - 1.0).abs() < 1e-12 && (p.y + 1.0).abs() < 1e-12, "{p:?}");
    }

    #[test]
    fn the_l_shape_has_one_reflex_corner_at_index_four() {
        let l = l_shape(10.0, 8.0, 3.0);
        assert_eq!(signed_area_displayed(&l), 10.0 * 3.0 + 3.0 * 5.0);
        let n = l.len();
        let reflex: Vec<usize> = (0..n)
            .filter(|&i| signed_area_displayed(&[l[(i + n - 1) % n], l[i], l[(i + 1) % n]]) < 0.0)
            .collect();
        assert_eq!(reflex, vec![4]);
    }

    #[test]
    fn a_disc_mask_has_about_pi_r_squared_pixels() {
        let mask = disc(Vec2::new(70.3, 70.6), 60.0, 141, 141);
        let area = PI * 60.0 * 60.0;
        // Pixel-centre sampling of a convex region errs by well under one pixel per boundary pixel;
        // 1% of the area is about 113 px against a perimeter of 377 px.
        assert!(
            (mask.count() as f64 - area).abs() < 0.01 * area,
            "{} vs {area}",
            mask.count()
        );
    }

    #[test]
    fn self_crossing_and_folded_polygons_are_not_simple() {
        let bow_tie = [
            Vec2::new(0.0, 0.0),
            Vec2::new(2.0, 2.0),
            Vec2::new(2.0, 0.0),
            Vec2::new(0.0, 2.0),
        ];
        assert!(!is_simple(&bow_tie));
        let folded = [Vec2::new(0.0, 0.0), Vec2::new(2.0, 0.0), Vec2::new(1.0, 0.0)];
        assert!(!is_simple(&folded));
        assert!(is_simple(&rectangle(2.0, 1.0)));
    }

    proptest! {
        #[test]
        fn rasterisation_agrees_with_point_in_polygon_on_every_pixel(
            shape in arb_placed_shape(2.0..=30.0),
        ) {
            let raster = rasterize_with_margin(&shape, 2);
            let mask = &raster.mask;
            for y in 0..mask.height() {
                for x in 0..mask.width() {
                    let centre = Vec2::new(x as f64 + 0.5, y as f64 + 0.5);
                    prop_assert_eq!(
                        mask.get(x as i64, y as i64),
                        point_in_polygon(centre, &raster.polygon),
                        "pixel ({}, {})", x, y
                    );
                }
            }
        }

        #[test]
        fn every_model_shape_is_simple_and_counter_clockwise_as_displayed(
            shape in arb_placed_shape(1.0..=100.0),
        ) {
            prop_assert!(signed_area_displayed(&shape) > 0.0);
            prop_assert!(is_simple(&shape));
        }

        #[test]
        fn the_margin_is_background_and_the_pixel_area_tracks_the_true_area(
            shape in arb_placed_shape(20.0..=80.0),
        ) {
            let raster = rasterize_with_margin(&shape, 3);
            let mask = &raster.mask;
            for y in 0..mask.height() as i64 {
                for x in 0..mask.width() as i64 {
                    let in_margin = x < 3 || y < 3 || x >= mask.width() as i64 - 3
                        || y >= mask.height() as i64 - 3;
                    prop_assert!(!(in_margin && mask.get(x, y)), "margin pixel ({}, {}) set", x, y);
                }
            }
            // Each pixel the boundary passes through is misclassified by at most its own area, and
            // a boundary of length L passes through at most about 2 L + 4 pixels (tolerance).
            let n = raster.polygon.len();
            let perimeter: f64 = (0..n).map(|i| raster.polygon[i].distance(raster.polygon[(i + 1) % n])).sum();
            let area = signed_area_displayed(&raster.polygon);
            prop_assert!((mask.count() as f64 - area).abs() <= 2.0 * perimeter + 4.0);
        }
    }
}
