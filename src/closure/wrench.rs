//! Primitive contact wrenches (docs/method.md section 4): w = (g.x, g.y, ((c - com) x g) / rho) for each
//! friction-cone edge g of a contact at c.
//!
//! The torque is taken about the centre of mass in raw image coordinates (`Vec2::cross`, positive
//! clockwise as displayed) and divided by rho, the largest distance from the com to a polygon
//! vertex, so that all three components are dimensionless and of comparable size. The edges have
//! normal component 1 (GraspIt!, Dex-Net convention), so every primitive wrench has length >= 1.

use crate::cones::cone_edges;
use crate::geometry::{Point2, Vec2};
use std::ops::Sub;

/// A planar wrench (force x, force y, torque / rho), all dimensionless.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wrench {
    pub fx: f64,
    pub fy: f64,
    /// Torque about the com divided by rho: ((c - com) x g) / rho.
    pub torque: f64,
}

impl Wrench {
    pub const ZERO: Self = Self {
        fx: 0.0,
        fy: 0.0,
        torque: 0.0,
    };

    pub const fn new(fx: f64, fy: f64, torque: f64) -> Self {
        Self { fx, fy, torque }
    }

    pub fn dot(self, o: Self) -> f64 {
        self.fx * o.fx + self.fy * o.fy + self.torque * o.torque
    }

    pub fn cross(self, o: Self) -> Self {
        Self::new(
            self.fy * o.torque - self.torque * o.fy,
            self.torque * o.fx - self.fx * o.torque,
            self.fx * o.fy - self.fy * o.fx,
        )
    }

    pub fn scale(self, s: f64) -> Self {
        Self::new(self.fx * s, self.fy * s, self.torque * s)
    }

    pub fn norm(self) -> f64 {
        self.dot(self).sqrt()
    }

    pub fn is_finite(self) -> bool {
        self.fx.is_finite() && self.fy.is_finite() && self.torque.is_finite()
    }
}

impl Sub for Wrench {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self::new(self.fx - o.fx, self.fy - o.fy, self.torque - o.torque)
    }
}

/// w = (e.x, e.y, ((c - com) x e) / rho): the wrench of a unit-multiplier force along `edge` applied
/// at `contact`.
pub fn primitive_wrench(contact: Point2, edge: Vec2, com: Point2, rho: f64) -> Wrench {
    Wrench::new(edge.x, edge.y, (contact - com).cross(edge) / rho)
}

/// The two primitive wrenches of a contact, `[w(g+), w(g-)]` (right edge, then left edge; see
/// [`crate::cones`]). The normal is normalised by [`cone_edges`].
pub fn contact_wrenches(contact: Point2, inward_normal: Vec2, mu: f64, com: Point2, rho: f64) -> [Wrench; 2] {
    let [g_plus, g_minus] = cone_edges(inward_normal, mu);
    [
        primitive_wrench(contact, g_plus, com, rho),
        primitive_wrench(contact, g_minus, com, rho),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_push_to_the_right_below_the_com_has_the_sign_of_the_raw_cross_product() {
        // Contact 2 px below the com (y down) pushing right: (0, 2) x (1, 0) = -2, divided by rho = 4.
        let w = primitive_wrench(Vec2::new(5.0, 7.0), Vec2::new(1.0, 0.0), Vec2::new(5.0, 5.0), 4.0);
        assert_eq!(w, Wrench::new(1.0, 0.0, -0.5));
    }

    #[test]
    fn contact_wrenches_come_from_the_right_edge_then_the_left_edge() {
        let com = Vec2::new(0.0, 0.0);
        let [right, left] = contact_wrenches(Vec2::new(0.0, -1.0), Vec2::new(0.0, 1.0), 0.5, com, 1.0);
        // n = (0, 1), t = (-1, 0): g+ = (-0.5, 1), g- = (0.5, 1); (0, -1) x g = g.x.
        assert_eq!(right, Wrench::new(-0.5, 1.0, -0.5));
        assert_eq!(left, Wrench::new(0.5, 1.0, 0.5));
    }
}
