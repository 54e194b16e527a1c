//! Plane geometry shared by every stage: points and vectors in the image frame; [`space`] holds
//! the 3-D points and vectors of the camera frame.
//!
//! The image frame has x to the right and y down, its origin at the top-left corner of the top-left
//! pixel, so pixel (i, j) covers [i, i+1] x [j, j+1] and its centre is (i + 0.5, j + 0.5). Lengths are
//! pixels. Because y points down, a loop that looks counter-clockwise on screen has a *negative*
//! shoelace sum in these coordinates; [`signed_area_displayed`] flips the sign so that "positive means
//! counter-clockwise as displayed", which is the only orientation word the rest of the crate uses.

pub mod camera;
pub mod line_fit;
pub mod plane;
pub mod space;

pub use space::{Point3, Vec3, Vec3Schema, unit};

use serde::{Deserialize, Serialize};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A point or a vector in the image frame (pixels). Serialised as `[x, y]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(from = "[f64; 2]", into = "[f64; 2]")]
pub struct Vec2 {
    pub x: f64,
    pub y: f64,
}

/// A position in the image frame; the same representation as a vector, named for intent.
pub type Point2 = Vec2;

impl Vec2 {
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    pub fn dot(self, o: Self) -> f64 {
        self.x * o.x + self.y * o.y
    }

    /// z component of the 3D cross product: positive when `o` is clockwise from `self` *as
    /// displayed* (y down), i.e. counter-clockwise in the maths convention of these raw numbers.
    pub fn cross(self, o: Self) -> f64 {
        self.x * o.y - self.y * o.x
    }

    pub fn norm(self) -> f64 {
        // No overflow guard needed (coordinates are pixels), and hypot costs a libm call in the grasp
        // search's inner loops.
        (self.x * self.x + self.y * self.y).sqrt()
    }

    pub fn norm_sq(self) -> f64 {
        self.dot(self)
    }

    /// Unit vector, or `None` for a vector too short to have a direction.
    pub fn normalized(self) -> Option<Self> {
        let n = self.norm();
        (n > 1e-12).then(|| self / n)
    }

    /// The inward normal of a boundary traversed in direction `self` counter-clockwise as
    /// displayed: the interior lies on the left as displayed, which is `(t.y, -t.x)` with y down.
    pub fn inward_normal_of_ccw_tangent(self) -> Self {
        Self::new(self.y, -self.x)
    }

    pub fn distance(self, o: Self) -> f64 {
        (self - o).norm()
    }

    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}

impl From<[f64; 2]> for Vec2 {
    fn from(a: [f64; 2]) -> Self {
        Self::new(a[0], a[1])
    }
}

impl From<Vec2> for [f64; 2] {
    fn from(v: Vec2) -> Self {
        [v.x, v.y]
    }
}

impl Add for Vec2 {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y)
    }
}

impl Sub for Vec2 {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y)
    }
}

impl Neg for Vec2 {
    type Output = Self;
    fn neg(self) -> Self {
        Self::new(-self.x, -self.y)
    }
}

impl Mul<f64> for Vec2 {
    type Output = Self;
    fn mul(self, s: f64) -> Self {
        Self::new(self.x * s, self.y * s)
    }
}

impl Div<f64> for Vec2 {
    type Output = Self;
    fn div(self, s: f64) -> Self {
        Self::new(self.x / s, self.y / s)
    }
}

/// Twice the signed area of a closed polygon, positive when it runs counter-clockwise *as
/// displayed* (y down). Shoelace formula with the sign flipped for the y-down frame.
pub fn signed_area_displayed(points: &[Point2]) -> f64 {
    let n = points.len();
    let mut s = 0.0;
    for i in 0..n {
        let a = points[i];
        let b = points[(i + 1) % n];
        s += a.cross(b);
    }
    -0.5 * s
}

/// Distance from `p` to the closed segment `[a, b]`.
pub fn distance_to_segment(p: Point2, a: Point2, b: Point2) -> f64 {
    let ab = b - a;
    let len_sq = ab.norm_sq();
    if len_sq <= 0.0 {
        return p.distance(a);
    }
    let s = ((p - a).dot(ab) / len_sq).clamp(0.0, 1.0);
    p.distance(a + ab * s)
}

/// Even-odd point-in-polygon test (ray casting). Points exactly on an edge may go either way.
pub fn point_in_polygon(p: Point2, polygon: &[Point2]) -> bool {
    let n = polygon.len();
    let mut inside = false;
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (polygon[i], polygon[j]);
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if p.x < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// For each pixel row y in `rows`, the x where the polygon's edges cross the row's centre line
/// v = y + 0.5, sorted: the even-odd rule of [`point_in_polygon`] for a whole row at once (a pixel
/// centre u is inside iff an odd number of crossings lie strictly right of it). Each edge is
/// visited once and crosses only the rows its y range covers, so a raster of the polygon costs
/// O(edges + crossings + pixels) instead of O(edges x pixels). The crossing x is computed by the
/// same expression as in [`point_in_polygon`], so both decide every pixel alike.
pub fn row_crossings(polygon: &[Point2], rows: std::ops::Range<u32>) -> Vec<Vec<f64>> {
    let mut out = vec![Vec::new(); rows.len()];
    let n = polygon.len();
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (polygon[i], polygon[j]);
        j = i;
        let (lo, hi) = (a.y.min(b.y), a.y.max(b.y));
        if !(lo.is_finite() && hi.is_finite()) || hi < f64::from(rows.start) {
            continue;
        }
        let first = (lo - 0.5).ceil().max(f64::from(rows.start));
        let mut y = first as u32;
        while y < rows.end && f64::from(y) + 0.5 <= hi {
            let v = f64::from(y) + 0.5;
            if (a.y > v) != (b.y > v) {
                out[(y - rows.start) as usize].push(a.x + (v - a.y) * (b.x - a.x) / (b.y - a.y));
            }
            y += 1;
        }
    }
    for row in &mut out {
        row.sort_by(f64::total_cmp);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_loop_that_looks_counter_clockwise_on_screen_has_positive_displayed_area() {
        // On screen (y down): top-left -> bottom-left -> bottom-right -> top-right is counter-clockwise.
        let square = [
            Vec2::new(0.0, 0.0),
            Vec2::new(0.0, 2.0),
            Vec2::new(2.0, 2.0),
            Vec2::new(2.0, 0.0),
        ];
        assert_eq!(signed_area_displayed(&square), 4.0);
        // Walking down the left side, the interior (x > 0) must be the inward normal.
        let n = Vec2::new(0.0, 1.0).inward_normal_of_ccw_tangent();
        assert_eq!(n, Vec2::new(1.0, 0.0));
    }

    #[test]
    fn distance_to_segment_clamps_to_the_end_points() {
        let (a, b) = (Vec2::new(0.0, 0.0), Vec2::new(10.0, 0.0));
        assert!((distance_to_segment(Vec2::new(5.0, 3.0), a, b) - 3.0).abs() < 1e-12);
        assert!((distance_to_segment(Vec2::new(13.0, 4.0), a, b) - 5.0).abs() < 1e-12);
    }

    proptest::proptest! {
        #[test]
        fn row_crossings_decide_every_pixel_as_point_in_polygon_does(
            raw in proptest::collection::vec((0.0f64..20.0, 0.0f64..20.0), 3..12),
            snap in proptest::bool::ANY,
        ) {
            // Random (often self-crossing) polygons; snapped ones put vertices on pixel corners
            // and edges through pixel centres' rows, as traced contours do.
            let polygon: Vec<Point2> = raw
                .iter()
                .map(|&(x, y)| if snap { Point2::new(x.round(), y.round()) } else { Point2::new(x, y) })
                .collect();
            let rows = row_crossings(&polygon, 2..18);
            for y in 2..18u32 {
                let crossings = &rows[(y - 2) as usize];
                for x in 0..21u32 {
                    let (u, v) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
                    let right = crossings.iter().filter(|&&c| u < c).count();
                    proptest::prop_assert_eq!(right % 2 == 1, point_in_polygon(Point2::new(u, v), &polygon));
                }
            }
        }
    }
}
