//! The pinch cone of a pair of regions: the open cone C = K_a ∩ (-K_b) of contact-line directions
//! d = c_b - c_a that lie strictly inside friction cone a while -d lies inside friction cone b.
//!
//! Both cones are arcs of directions: K_a is (phi_a - alpha, phi_a + alpha) about the angle phi_a
//! of n_a, -K_b the same about the angle of -n_b, with alpha = atan(mu). With Delta the angle from
//! n_a to -n_b (in (-pi, pi]) they meet iff |Delta| < 2 alpha, in the arc centred at
//! phi_a + Delta / 2 of half-angle gamma = alpha - |Delta| / 2 (< pi / 2), which is the
//! intersection of two half-planes through the origin. That is all of the geometry of the normals:
//! whether they can be antipodal at all is |Delta| < 2 alpha, decided before any position is looked at.

use crate::geometry::Vec2;

/// The cone the search works with is narrower than the friction cones by this angle on every side,
/// rad: a direction it accepts makes an angle at least this much below atan(mu) with both normals,
/// so every placement the search certifies is strictly force-closure, well outside the hull test's
/// numerical band. 1e-6 rad. Placements closing by less than this are not found.
pub const PAIR_ANGLE_MARGIN_RAD: f64 = 1e-6;

/// An open convex cone of directions in the plane, narrower than a half-plane, as the arc
/// (bisector angle - half_angle, bisector angle + half_angle).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct DirectionCone {
    /// Unit h_lo, h_hi: d is in the cone iff h_lo . d > 0 and h_hi . d > 0.
    pub half_planes: [Vec2; 2],
    /// Unit direction of the cone's axis.
    pub bisector: Vec2,
    /// gamma, rad: every unit vector u of the cone has u . bisector > cos(gamma).
    pub half_angle_rad: f64,
}

impl DirectionCone {
    /// The pinch cone K_a ∩ (-K_b) for the inward normals `n_a`, `n_b` (any length > 0) and
    /// friction cones of half-angle `alpha_rad`, or None when it is empty.
    pub fn pinch(n_a: Vec2, n_b: Vec2, alpha_rad: f64) -> Option<Self> {
        let phi_a = n_a.y.atan2(n_a.x);
        let delta = angle_between(n_a, -n_b);
        let half_angle_rad = alpha_rad - 0.5 * delta.abs();
        if half_angle_rad.is_nan() || half_angle_rad <= 0.0 {
            return None;
        }
        let axis = phi_a + 0.5 * delta;
        let unit = |angle: f64| Vec2::new(angle.cos(), angle.sin());
        let (lo, hi) = (unit(axis - half_angle_rad), unit(axis + half_angle_rad));
        // cross(lo, d) > 0 and cross(d, hi) > 0: d turned from lo towards hi, by less than pi.
        Some(Self {
            half_planes: [Vec2::new(-lo.y, lo.x), Vec2::new(hi.y, -hi.x)],
            bisector: unit(axis),
            half_angle_rad,
        })
    }

    /// The opposite cone, -C: the spread grip's directions.
    pub fn negated(&self) -> Self {
        Self {
            half_planes: self.half_planes.map(|h| -h),
            bisector: -self.bisector,
            half_angle_rad: self.half_angle_rad,
        }
    }
}

/// The signed angle from `u` to `v`, in (-pi, pi] (raw coordinates).
fn angle_between(u: Vec2, v: Vec2) -> f64 {
    u.cross(v).atan2(u.dot(v))
}

/// Whether some direction d has d strictly inside the friction cone of `n_a` and -d strictly
/// inside that of `n_b` (half-angle atan(mu)): the angle between n_a and -n_b is below 2 atan(mu).
/// The same condition serves the spread grip (negate d). False for normals of zero length.
pub fn normals_can_be_antipodal(n_a: Vec2, n_b: Vec2, mu: f64) -> bool {
    let (len_a, len_b) = (n_a.norm(), n_b.norm());
    len_a > 1e-12 && len_b > 1e-12 && angle_between(n_a, -n_b).abs() < 2.0 * mu.atan()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pinch_cone_holds_exactly_the_directions_inside_both_friction_cones() {
        let mut rng = crate::closure::test_shapes::Rng::new(99);
        for _ in 0..2_000 {
            let n_a = Vec2::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
            let n_b = Vec2::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
            let mu = rng.uniform(0.01, 2.0);
            let cone = DirectionCone::pinch(n_a, n_b, mu.atan());
            assert_eq!(cone.is_some(), normals_can_be_antipodal(n_a, n_b, mu));
            for _ in 0..20 {
                let d = Vec2::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
                let inside_both =
                    d.cross(n_a).abs() < mu * d.dot(n_a) && d.cross(n_b).abs() < -mu * d.dot(n_b);
                let in_cone = cone.is_some_and(|c| c.half_planes.iter().all(|h| h.dot(d) > 0.0));
                // Directions within 1e-9 of an edge may go either way.
                let near_edge = [n_a, -n_b].iter().any(|&n| {
                    let angle = angle_between(n, d).abs();
                    (angle - mu.atan()).abs() < 1e-9
                });
                assert!(near_edge || inside_both == in_cone, "{n_a:?} {n_b:?} {mu} {d:?}");
                if let (true, Some(c)) = (in_cone, cone) {
                    let u = d / d.norm();
                    assert!(u.dot(c.bisector) >= c.half_angle_rad.cos() - 1e-12);
                    assert!(c.negated().half_planes.iter().all(|h| h.dot(-d) > 0.0));
                }
            }
        }
    }
}
