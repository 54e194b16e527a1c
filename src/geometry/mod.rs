//! Plane geometry shared by every stage: points and vectors in the image frame.
//!
//! The image frame has x to the right and y down, its origin at the top-left corner of the top-left
//! pixel, so pixel (i, j) covers [i, i+1] x [j, j+1] and its centre is (i + 0.5, j + 0.5). Lengths are
//! pixels. Because y points down, a loop that looks counter-clockwise on screen has a *negative*
//! shoelace sum in these coordinates; [`signed_area_displayed`] flips the sign so that "positive means
//! counter-clockwise as displayed", which is the only orientation word the rest of the crate uses.

pub mod line_fit;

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
}
