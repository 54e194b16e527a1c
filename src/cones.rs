//! Friction cones of point contacts with friction (hard finger, docs/method.md section 3): the exact planar
//! cone of half-angle atan(mu), given by its two edges.
//!
//! A finger touching the object at `c` with unit inward normal `n` can push with any force
//! `f = f_n n + f_t t`, `f_n >= 0`, `|f_t| <= mu f_n` (Coulomb). In the plane this set is exactly the
//! cone spanned by two edges, with no linearisation:
//!
//! ```text
//! t  = n rotated by +90 degrees in raw image coordinates = (-n.y, n.x)
//! g+ = n + mu t        g- = n - mu t        (normal component 1, length sqrt(1 + mu^2))
//! ```
//!
//! **Which edge is which on screen.** A +90 degree rotation in raw coordinates is counter-clockwise
//! in the maths convention of the numbers, but because y points down it looks *clockwise* on screen.
//! Standing at the apex and looking into the object along `n`, as displayed, `t` points to the
//! viewer's right, so `g+` is the **right** edge and `g-` the **left** edge. Example: a finger on the
//! top side of an object pushes down the screen, `n = (0, 1)`; then `t = (-1, 0)` points to the
//! screen's left, which is the right hand of someone facing down the screen, and `g+ = (-mu, 1)`.

use crate::geometry::{Point2, Vec2};
use serde::Serialize;

/// A friction cone drawn as the paper's triangle {u1, u2, u3}: the apex at the contact and one point
/// on each edge, `cone_length_px` from the apex. Left and right are as seen from the apex looking
/// into the object on screen (module doc).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct FrictionCone {
    /// The contact point, px.
    pub apex: Point2,
    /// `apex + cone_length_px * unit(g-)`, px: the left edge as displayed.
    pub left: Point2,
    /// `apex + cone_length_px * unit(g+)`, px: the right edge as displayed.
    pub right: Point2,
    /// atan(mu), radians: the angle between the inward normal and either edge.
    pub half_angle_rad: f64,
}

/// The two cone edges `[g+, g-]` = `[right edge, left edge]` as displayed, each with normal
/// component exactly 1: `g+ = n + mu t`, `g- = n - mu t`, `t = (-n.y, n.x)`, `n` the unit inward normal.
///
/// `inward_normal` need not have unit length: it is normalised first. A normal with no direction
/// (length <= 1e-12, or not finite) gives two zero edges: a contact that can push nowhere.
///
/// ```
/// use graspd::cones::cone_edges;
/// use graspd::geometry::Vec2;
/// let [right, left] = cone_edges(Vec2::new(0.0, 2.0), 0.5);
/// assert_eq!((right, left), (Vec2::new(-0.5, 1.0), Vec2::new(0.5, 1.0)));
/// ```
pub fn cone_edges(inward_normal: Vec2, mu: f64) -> [Vec2; 2] {
    let Some(n) = unit_normal(inward_normal) else {
        return [Vec2::default(); 2];
    };
    let t = Vec2::new(-n.y, n.x);
    [n + t * mu, n - t * mu]
}

/// The friction cone at `contact` as three points (apex, left, right) for display and for the
/// grasp database. Edges have length `cone_length_px`; `half_angle_rad = atan(mu)`.
pub fn friction_cone(contact: Point2, inward_normal: Vec2, mu: f64, cone_length_px: f64) -> FrictionCone {
    let [g_plus, g_minus] = cone_edges(inward_normal, mu);
    // Both edges have length sqrt(1 + mu^2) (n is unit and t is perpendicular to it); a zero normal
    // gives zero edges and so a degenerate triangle at the apex.
    let edge_scale = cone_length_px / (1.0 + mu * mu).sqrt();
    FrictionCone {
        apex: contact,
        left: contact + g_minus * edge_scale,
        right: contact + g_plus * edge_scale,
        half_angle_rad: mu.atan(),
    }
}

/// Unit vector along `v`, or `None` when `v` has no direction (length <= 1e-12 or not finite).
pub(crate) fn unit_normal(v: Vec2) -> Option<Vec2> {
    if !v.is_finite() {
        return None;
    }
    let len = (v.x * v.x + v.y * v.y).sqrt();
    (len > 1e-12 && len.is_finite()).then(|| v / len)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn a_finger_pushing_down_the_screen_has_its_right_edge_towards_the_screen_left() {
        // Contact on the top side of an object: the object lies below, n = (0, 1).
        let cone = friction_cone(Vec2::new(10.0, 20.0), Vec2::new(0.0, 1.0), 0.5, 10.0);
        // Facing down the screen, one's right hand is on the screen's left: smaller x.
        assert!(cone.right.x < cone.apex.x && cone.left.x > cone.apex.x);
        assert!(cone.right.y > cone.apex.y && cone.left.y > cone.apex.y);
        // Edges of length 10 px at atan(0.5) from the normal (tolerance 1e-12 px).
        let expected_dx = 10.0 * 0.5f64.atan().sin();
        assert!((cone.right.x - (10.0 - expected_dx)).abs() < 1e-12);
        assert!((cone.left.x - (10.0 + expected_dx)).abs() < 1e-12);
        assert!((cone.half_angle_rad - 0.5f64.atan()).abs() < 1e-15);
    }

    #[test]
    fn a_finger_pushing_right_on_screen_has_its_right_edge_pointing_down_the_screen() {
        // Contact on the left side of an object, n = (1, 0): facing right, the right hand points down
        // the screen (larger y).
        let [right, left] = cone_edges(Vec2::new(1.0, 0.0), 0.3);
        assert_eq!(right, Vec2::new(1.0, 0.3));
        assert_eq!(left, Vec2::new(1.0, -0.3));
    }

    #[test]
    fn a_normal_with_no_direction_gives_zero_edges_and_a_degenerate_cone() {
        assert_eq!(cone_edges(Vec2::new(0.0, 0.0), 0.5), [Vec2::default(); 2]);
        assert_eq!(cone_edges(Vec2::new(f64::NAN, 1.0), 0.5), [Vec2::default(); 2]);
        let cone = friction_cone(Vec2::new(3.0, 4.0), Vec2::new(0.0, 0.0), 0.5, 10.0);
        assert_eq!((cone.left, cone.right), (cone.apex, cone.apex));
    }

    proptest! {
        #[test]
        fn edges_have_normal_component_one_and_open_by_twice_the_half_angle(
            angle in -3.2f64..3.2, len in 0.01f64..100.0, mu in 0.0f64..3.0,
        ) {
            let n = Vec2::new(angle.cos(), angle.sin());
            let [right, left] = cone_edges(n * len, mu);
            // Tolerances 1e-12 (normal and tangential components) and 1e-12 rad (angles).
            prop_assert!((right.dot(n) - 1.0).abs() < 1e-12 && (left.dot(n) - 1.0).abs() < 1e-12);
            let t = Vec2::new(-n.y, n.x);
            prop_assert!((right.dot(t) - mu).abs() < 1e-12 && (left.dot(t) + mu).abs() < 1e-12);
            let opening = left.cross(right).atan2(left.dot(right));
            prop_assert!((opening - 2.0 * mu.atan()).abs() < 1e-12);
            let cone = friction_cone(Vec2::new(5.0, -7.0), n * len, mu, 12.5);
            prop_assert!((cone.left.distance(cone.apex) - 12.5).abs() < 1e-9);
            prop_assert!((cone.right.distance(cone.apex) - 12.5).abs() < 1e-9);
        }
    }
}
