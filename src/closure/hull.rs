//! The exact force-closure test at fixed contacts (docs/method.md section 4, ground truth): is the origin
//! strictly inside the convex hull of the 2N primitive wrenches, and how far inside (Ferrari-Canny
//! epsilon, L1 version)?
//!
//! **The maths.** Each contact i contributes the wrenches w(g+_i), w(g-_i) of its two cone edges
//! ([`super::wrench`]). A force inside cone i is a nonnegative combination of its edges, so the
//! grasp can resist every external wrench iff the wrenches positively span R^3, which holds iff the
//! origin is an interior point of their convex hull W. That requires W to be full-dimensional: the
//! 3 x 2N wrench matrix has rank 3. Ferrari and Canny's epsilon for the L1 bound (the sum of the
//! normal forces at most 1) is the radius of the largest ball about the origin inside W: the
//! distance from the origin to the nearest facet plane of W.
//!
//! **The algorithm.** Brute-force facet enumeration: every triple of wrenches that is not collinear
//! spans a plane; the plane is a facet plane of W iff no wrench lies strictly on either side of it
//! (then the triangle is a 2-face of W, so the plane is a facet's). Every facet of a 3D polytope
//! contains three non-collinear wrenches, so all facets are found, whatever the number of wrenches
//! on a facet, repeated wrenches (mu = 0 gives g+ = g-) or collinear runs. With an outward unit
//! normal u and a point b of the facet, the origin's signed distance inside the facet is u . b, and
//!
//! ```text
//! margin = min over facets of u_f . b_f      (> 0 iff the origin is interior)
//! ```
//!
//! Cost: C(2N, 3) triples, each rejected after a few wrenches typically: 20 triples for N = 3.
//!
//! **Numerics.** Each plane is built at the triangle's largest angle, from its two shortest edges,
//! so its normal is accurate to about 4 eps / sin(largest angle) (eps = 2^-52). Triples whose
//! largest angle has a sine below [`COLLINEAR_SIN_TOL`] are treated as collinear. A wrench counts as
//! on a plane within [`BOUNDARY_TOL`] times the largest wrench length plus the plane's own error
//! bound, and the origin must be more than `BOUNDARY_TOL` times that length inside every facet to
//! count as interior. Decisions are therefore exact except within that band around the
//! force-closure boundary, and except for a facet all of whose triples are slivers (width below
//! 1e-6 of their length), which is missed: that can only matter within about that width of the
//! boundary. The linear rank is 3 whenever the scan meets a supporting plane with a wrench off it or
//! a flat hull off the origin, and is only computed (pivoted Gram-Schmidt, [`RANK_TOL`]) in the
//! remaining degenerate cases.

use super::wrench::{Wrench, primitive_wrench};
use super::{ClosureError, MAX_CONTACTS};
use crate::cones::unit_normal;
use crate::geometry::{Point2, Vec2};
use serde::Serialize;

/// Relative distance tolerance: a wrench within `BOUNDARY_TOL * max |w|` of a plane is on it, and the
/// origin must be farther than that inside every facet to be interior. 1e-10.
pub const BOUNDARY_TOL: f64 = 1e-10;

/// Relative rank tolerance: a wrench within `RANK_TOL * max |w|` of the span of the others adds no
/// dimension. 1e-12.
pub const RANK_TOL: f64 = 1e-12;

/// A triple of wrenches whose largest angle has a sine below this is treated as collinear (its plane
/// would carry more rounding error than [`BOUNDARY_TOL`]). 1e-6.
pub const COLLINEAR_SIN_TOL: f64 = 1e-6;

const EPS: f64 = f64::EPSILON;

/// A point contact with friction: where the finger touches, and the object's inward normal there.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Contact {
    /// Contact point in the image frame, px.
    pub point: Point2,
    /// Inward normal (into the object). Need not be unit: it is normalised before use.
    pub inward_normal: Vec2,
}

/// The outcome of [`wrench_hull_test`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct HullTest {
    /// The origin lies strictly inside the hull of the primitive wrenches (by more than the
    /// numerical band [`BOUNDARY_TOL`] times the largest wrench length).
    pub force_closure: bool,
    /// Ferrari-Canny epsilon (L1): distance from the origin to the nearest facet of the wrench hull
    /// when `force_closure`, and exactly 0 otherwise (a grasp that cannot resist some wrench).
    pub epsilon_l1: f64,
    /// The origin's signed distance to the nearest facet plane: equal to `epsilon_l1` when
    /// force-closure; when the origin is outside, minus the largest facet-plane violation, whose size
    /// is a lower bound on the origin's distance to the hull; for a flat hull (all wrenches on one
    /// plane that misses the origin), minus the distance to that plane; 0 when the wrenches span
    /// fewer than 3 dimensions. Useful to tell borderline cases (|margin| tiny) from clear ones.
    pub margin_l1: f64,
    /// Numerical rank of the 3 x 2N wrench matrix (0 to 3): force closure needs 3.
    pub rank: usize,
}

/// The exact force-closure test and epsilon for any number of contacts, 1 to [`MAX_CONTACTS`].
///
/// `com` is the centre of mass (torque reference) and `rho > 0` the torque scale (the largest
/// distance from the com to a polygon vertex, px). Errors are for inputs that cannot be tested:
/// no contacts, too many, mu not in [0, [`super::MAX_FRICTION`]], rho not positive, non-finite
/// coordinates, a normal with no direction. Allocation free: the wrenches live on the stack (a
/// 6-wrench buffer for N <= 3, 16 for N <= 8, 128 otherwise).
///
/// ```
/// use graspd::closure::{Contact, wrench_hull_test};
/// use graspd::geometry::Vec2;
/// // Square of side 2 about the origin: midpoints of the left, right and bottom sides (y down).
/// let c = |x, y, nx, ny| Contact { point: Vec2::new(x, y), inward_normal: Vec2::new(nx, ny) };
/// let grasp = [c(-1.0, 0.0, 1.0, 0.0), c(1.0, 0.0, -1.0, 0.0), c(0.0, 1.0, 0.0, -1.0)];
/// let test = wrench_hull_test(&grasp, 0.5, Vec2::new(0.0, 0.0), 1.0)?;
/// assert!(test.force_closure && (test.epsilon_l1 - 1.0 / 3.0).abs() < 1e-9);
/// # Ok::<(), graspd::closure::ClosureError>(())
/// ```
pub fn wrench_hull_test(
    contacts: &[Contact],
    mu: f64,
    com: Point2,
    rho: f64,
) -> Result<HullTest, ClosureError> {
    super::validate_inputs(contacts.len(), mu, com, rho)?;
    match contacts.len() {
        0..=3 => {
            let mut buf = [Wrench::ZERO; 6];
            test_with_buffer(contacts, mu, com, rho, &mut buf)
        }
        4..=8 => {
            let mut buf = [Wrench::ZERO; 16];
            test_with_buffer(contacts, mu, com, rho, &mut buf)
        }
        _ => {
            let mut buf = [Wrench::ZERO; 2 * MAX_CONTACTS];
            test_with_buffer(contacts, mu, com, rho, &mut buf)
        }
    }
}

fn test_with_buffer(
    contacts: &[Contact],
    mu: f64,
    com: Point2,
    rho: f64,
    buf: &mut [Wrench],
) -> Result<HullTest, ClosureError> {
    let count = 2 * contacts.len();
    let Some(wrenches) = buf.get_mut(..count) else {
        return Err(ClosureError::TooManyContacts {
            count: contacts.len(),
            max: MAX_CONTACTS,
        });
    };
    fill_wrenches(contacts, mu, com, rho, wrenches)?;
    Ok(hull_test_of_wrenches(wrenches))
}

/// Writes the two primitive wrenches of every contact into `out` (length 2 x contacts).
fn fill_wrenches(
    contacts: &[Contact],
    mu: f64,
    com: Point2,
    rho: f64,
    out: &mut [Wrench],
) -> Result<(), ClosureError> {
    for (index, (contact, pair)) in contacts.iter().zip(out.chunks_exact_mut(2)).enumerate() {
        if !contact.point.is_finite() {
            return Err(ClosureError::NonFiniteContact { index });
        }
        let Some(n) = unit_normal(contact.inward_normal) else {
            return Err(ClosureError::DegenerateNormal {
                index,
                nx: contact.inward_normal.x,
                ny: contact.inward_normal.y,
            });
        };
        // The edges of [`crate::cones::cone_edges`], from the normal already normalised here.
        let t = Vec2::new(-n.y, n.x);
        let plus = primitive_wrench(contact.point, n + t * mu, com, rho);
        let minus = primitive_wrench(contact.point, n - t * mu, com, rho);
        if !plus.is_finite() || !minus.is_finite() {
            return Err(ClosureError::NonFiniteWrench { index });
        }
        pair[0] = plus;
        pair[1] = minus;
    }
    Ok(())
}

/// The hull test on given wrenches (any number; at least 4 are needed for force closure).
pub fn hull_test_of_wrenches(w: &[Wrench]) -> HullTest {
    scan(w)
}

/// True only when [`wrench_hull_test`] on three contacts at `mu` calls them open, decided from the
/// plane through the primitive wrenches `triple` alone (wrench 2i is contact i's edge n + mu t,
/// 2i + 1 its edge n - mu t): one plane instead of twenty, for [`super::min_friction`], which knows
/// the triple that should support the hull just below the threshold.
///
/// The scan meets that triple and builds the same plane from the same wrenches, bit for bit; if no
/// wrench is strictly on both sides of it and the origin is no more than the band inside it, the
/// scan returns open there (a flat hull) or counts the plane as a facet whose margin bounds its
/// minimum from above. False says nothing: the full test decides then.
pub(crate) fn open_by_plane_of(
    contacts: &[Contact; 3],
    mu: f64,
    com: Point2,
    rho: f64,
    triple: [usize; 3],
) -> Result<bool, ClosureError> {
    super::validate_inputs(contacts.len(), mu, com, rho)?;
    let mut w = [Wrench::ZERO; 6];
    fill_wrenches(contacts, mu, com, rho, &mut w)?;
    let mut triple = triple;
    triple.sort_unstable();
    let [i, j, k] = triple;
    if i == j || j == k || k >= w.len() {
        return Ok(false);
    }
    let scale = w.iter().fold(0.0f64, |m, x| m.max(x.norm()));
    if !(scale > 0.0 && scale.is_finite()) {
        return Ok(false);
    }
    let base_tol = BOUNDARY_TOL * scale;
    let Some(plane) = WrenchPlane::through(w[i], w[j], w[k], base_tol, scale) else {
        return Ok(false);
    };
    let (mut above, mut below) = (false, false);
    for (l, &x) in w.iter().enumerate() {
        if l == i || l == j || l == k {
            continue;
        }
        let d = plane.normal.dot(x - plane.base);
        above |= d > plane.tol;
        below |= d < -plane.tol;
    }
    if above && below {
        return Ok(false);
    }
    if !above && !below {
        return Ok(true);
    }
    let origin_side = plane.normal.dot(plane.base) / plane.len;
    let margin = if above { -origin_side } else { origin_side };
    Ok(margin <= base_tol)
}

fn scan(w: &[Wrench]) -> HullTest {
    let scale = w.iter().fold(0.0f64, |m, x| m.max(x.norm()));
    let not_closed = |margin_l1, rank| HullTest {
        force_closure: false,
        epsilon_l1: 0.0,
        margin_l1,
        rank,
    };
    if !(scale > 0.0 && scale.is_finite()) {
        return not_closed(0.0, 0);
    }
    // The linear rank is 3 whenever the scan meets a wrench off a supporting plane or a flat hull
    // off the origin; it is computed only in the remaining, degenerate cases.
    let n = w.len();
    let base_tol = BOUNDARY_TOL * scale;
    let mut min_margin = f64::INFINITY;
    let mut facet_planes = 0usize;
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let Some(plane) = WrenchPlane::through(w[i], w[j], w[k], base_tol, scale) else {
                    continue;
                };
                let (mut above, mut below) = (false, false);
                for (l, &x) in w.iter().enumerate() {
                    if l == i || l == j || l == k {
                        continue;
                    }
                    let d = plane.normal.dot(x - plane.base);
                    above |= d > plane.tol;
                    below |= d < -plane.tol;
                    if above && below {
                        break;
                    }
                }
                if above && below {
                    continue;
                }
                // Signed distance of the origin inside the plane: the wrenches are on the side
                // opposite the outward normal u, so the origin is inside by u . base.
                let origin_side = plane.normal.dot(plane.base) / plane.len;
                if !above && !below {
                    // Every wrench on one plane: W is flat, the origin at best on its boundary.
                    if origin_side.abs() > base_tol {
                        return not_closed(-origin_side.abs(), 3);
                    }
                    let rank = linear_rank(w, scale);
                    return not_closed(if rank < 3 { 0.0 } else { -origin_side.abs() }, rank);
                }
                let margin = if above { -origin_side } else { origin_side };
                min_margin = min_margin.min(margin);
                facet_planes += 1;
            }
        }
    }
    if facet_planes == 0 || !min_margin.is_finite() {
        // Every triple collinear: the wrenches lie on a line.
        return not_closed(0.0, linear_rank(w, scale));
    }
    let rank = 3;
    let force_closure = min_margin > base_tol;
    HullTest {
        force_closure,
        epsilon_l1: if force_closure { min_margin } else { 0.0 },
        margin_l1: min_margin,
        rank,
    }
}

/// A plane through three wrenches: a point on it, a normal (not unit, sign arbitrary) and its
/// length, and the tolerance for raw distances `normal . (x - base)` (= length x distance).
struct WrenchPlane {
    base: Wrench,
    normal: Wrench,
    len: f64,
    tol: f64,
}

impl WrenchPlane {
    /// The plane through `a`, `b`, `c`, or `None` when they are collinear within
    /// [`COLLINEAR_SIN_TOL`]. The normal is the cross product of the two edges at the triangle's
    /// largest angle (opposite the longest edge), the best-conditioned choice: its direction is
    /// accurate to about 4 eps / sin(angle). The tolerance is `distance_tol` plus that error over
    /// distances up to 2 `scale`, with a safety factor of 8, i.e. 64 eps scale / sin(angle) in
    /// distance, bounded without a second square root by sqrt(l1 l2) <= (l1 + l2) / 2.
    fn through(a: Wrench, b: Wrench, c: Wrench, distance_tol: f64, scale: f64) -> Option<Self> {
        let (ab, bc, ca) = (b - a, c - b, a - c);
        let (lab, lbc, lca) = (ab.dot(ab), bc.dot(bc), ca.dot(ca));
        // Vertex opposite the longest edge, with its two edges pointing away from it.
        let (base, e1, e2, l1, l2) = if lab >= lbc && lab >= lca {
            (c, ca.scale(-1.0), bc, lca, lbc)
        } else if lbc >= lca {
            (a, ab, ca.scale(-1.0), lab, lca)
        } else {
            (b, bc, ab.scale(-1.0), lbc, lab)
        };
        let normal = e1.cross(e2);
        let len_sq = normal.dot(normal);
        // Written so that NaN counts as collinear.
        let spans_a_plane = len_sq > COLLINEAR_SIN_TOL * COLLINEAR_SIN_TOL * l1 * l2;
        if !spans_a_plane {
            return None;
        }
        let len = len_sq.sqrt();
        let tol = distance_tol * len + 32.0 * EPS * scale * (l1 + l2);
        Some(Self {
            base,
            normal,
            len,
            tol,
        })
    }
}

/// Numerical rank of the wrench matrix: column-pivoted Gram-Schmidt in R^3, a direction counting
/// when some wrench sticks out of the span of the previous ones by more than `RANK_TOL * scale`.
fn linear_rank(w: &[Wrench], scale: f64) -> usize {
    let tol = RANK_TOL * scale;
    let Some(first) = largest(w.iter().copied()) else {
        return 0;
    };
    let first_len = first.norm();
    if first_len <= tol {
        return 0;
    }
    let q1 = first.scale(1.0 / first_len);
    let Some(second) = largest(w.iter().map(|&x| x - q1.scale(q1.dot(x)))) else {
        return 1;
    };
    let second_len = second.norm();
    if second_len <= tol {
        return 1;
    }
    let q2 = second.scale(1.0 / second_len);
    let q3 = q1.cross(q2);
    let out_of_plane = w.iter().fold(0.0f64, |m, x| m.max(q3.dot(*x).abs()));
    if out_of_plane > tol { 3 } else { 2 }
}

fn largest(it: impl Iterator<Item = Wrench>) -> Option<Wrench> {
    it.fold(None, |best: Option<Wrench>, x| match best {
        Some(b) if b.dot(b) >= x.dot(x) => Some(b),
        _ => Some(x),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closure::test_shapes::contact;
    use crate::closure::test_shapes::{
        Rng, contacts_on_polygon, random_polygon, regular_polygon, rotate, torque_scale,
    };
    use crate::closure::wrench::contact_wrenches;
    use crate::geometry::signed_area_displayed;
    use proptest::prelude::*;

    fn test(contacts: &[Contact], mu: f64, com: Point2, rho: f64) -> HullTest {
        match wrench_hull_test(contacts, mu, com, rho) {
            Ok(t) => t,
            Err(e) => panic!("valid input rejected: {e}"),
        }
    }

    /// Unit equilateral triangle, centroid at the origin, ccw as displayed (y down).
    fn equilateral(side: f64) -> Vec<Point2> {
        let tri = regular_polygon(3, side, Vec2::new(0.0, 0.0));
        assert!(signed_area_displayed(&tri) > 0.0);
        tri
    }

    #[test]
    fn equilateral_triangle_edge_midpoints_are_not_closed_without_friction() {
        let tri = equilateral(1.0);
        let grasp = contacts_on_polygon(&tri, &[(0, 0.5), (1, 0.5), (2, 0.5)]);
        let t = test(
            &grasp,
            0.0,
            Vec2::new(0.0, 0.0),
            torque_scale(&tri, Vec2::new(0.0, 0.0)),
        );
        assert!(!t.force_closure);
        assert_eq!(t.epsilon_l1, 0.0);
        // The three normals meet at the centroid: no torque at all, rank 2.
        assert_eq!(t.rank, 2);
    }

    #[test]
    fn equilateral_triangle_edge_midpoints_have_epsilon_mu_times_inradius_over_circumradius() {
        // Closed form mu r / R = mu / 2; known answers 0.15 and 0.25 (tolerance 1e-6).
        for side in [1.0, 37.0] {
            let tri = equilateral(side);
            let rho = torque_scale(&tri, Vec2::new(0.0, 0.0));
            assert!((rho - side / 3f64.sqrt()).abs() < 1e-12 * side);
            let grasp = contacts_on_polygon(&tri, &[(0, 0.5), (1, 0.5), (2, 0.5)]);
            for (mu, expected) in [(0.3, 0.15), (0.5, 0.25)] {
                let t = test(&grasp, mu, Vec2::new(0.0, 0.0), rho);
                assert!(t.force_closure && t.rank == 3);
                assert!(
                    (t.epsilon_l1 - expected).abs() < 1e-6,
                    "mu {mu}: eps {}",
                    t.epsilon_l1
                );
                assert_eq!(t.epsilon_l1, t.margin_l1);
            }
        }
    }

    #[test]
    fn square_left_right_and_bottom_midpoints_close_with_epsilon_one_third() {
        let grasp = [
            contact(-1.0, 0.0, 1.0, 0.0),
            contact(1.0, 0.0, -1.0, 0.0),
            contact(0.0, 1.0, 0.0, -1.0),
        ];
        let t = test(&grasp, 0.5, Vec2::new(0.0, 0.0), 1.0);
        assert!(t.force_closure);
        assert!((t.epsilon_l1 - 1.0 / 3.0).abs() < 1e-6, "eps {}", t.epsilon_l1);
    }

    #[test]
    fn square_two_bottom_contacts_and_one_on_top_close_with_epsilon_mu() {
        // Bottom side y = 1 (normal up the screen), top side y = -1 (normal down the screen).
        let grasp = [
            contact(-0.5, 1.0, 0.0, -1.0),
            contact(0.5, 1.0, 0.0, -1.0),
            contact(0.0, -1.0, 0.0, 1.0),
        ];
        let t = test(&grasp, 0.3, Vec2::new(0.0, 0.0), 1.0);
        assert!(t.force_closure);
        assert!((t.epsilon_l1 - 0.3).abs() < 1e-6, "eps {}", t.epsilon_l1);
    }

    #[test]
    fn contacts_at_a_fraction_along_every_edge_close_just_above_the_critical_friction() {
        // Regular triangle of side L: closed iff mu > |s - 1/2| L / r; s = 0.1 gives 1.385641.
        let side = 1.0;
        let tri = equilateral(side);
        let inradius = side / (2.0 * 3f64.sqrt());
        let s = 0.1;
        let critical = (s - 0.5f64).abs() * side / inradius;
        assert!((critical - 1.385641).abs() < 1e-6);
        let grasp = contacts_on_polygon(&tri, &[(0, s), (1, s), (2, s)]);
        let rho = torque_scale(&tri, Vec2::new(0.0, 0.0));
        let above = test(&grasp, critical + 1e-6, Vec2::new(0.0, 0.0), rho);
        let below = test(&grasp, critical - 1e-6, Vec2::new(0.0, 0.0), rho);
        assert!(above.force_closure && above.epsilon_l1 > 0.0);
        assert!(!below.force_closure && below.margin_l1 < 0.0);
    }

    #[test]
    fn three_point_bending_closes_with_little_friction() {
        // Bar [0, 10] x [0, 1] (y down): two fingers press down on the top near the ends, one presses
        // up on the bottom between them.
        let bar = [
            Vec2::new(0.0, 0.0),
            Vec2::new(0.0, 1.0),
            Vec2::new(10.0, 1.0),
            Vec2::new(10.0, 0.0),
        ];
        let com = Vec2::new(5.0, 0.5);
        let grasp = [
            contact(1.0, 0.0, 0.0, 1.0),
            contact(9.0, 0.0, 0.0, 1.0),
            contact(5.0, 1.0, 0.0, -1.0),
        ];
        let rho = torque_scale(&bar, com);
        for mu in [0.01, 0.05, 0.3] {
            let t = test(&grasp, mu, com, rho);
            assert!(t.force_closure, "mu {mu}: {t:?}");
        }
        assert!(!test(&grasp, 0.0, com, rho).force_closure);
    }

    #[test]
    fn bottom_left_and_a_chamfer_between_them_all_push_one_way_and_do_not_close() {
        let shape = crate::closure::test_shapes::chamfered_square();
        assert!(signed_area_displayed(&shape) > 0.0);
        let grasp = contacts_on_polygon(&shape, &[(0, 3.0 / 7.0), (1, 0.5), (2, 3.0 / 7.0)]);
        let com = Vec2::new(5.0, 5.0);
        let t = test(&grasp, 0.5, com, torque_scale(&shape, com));
        assert!(!t.force_closure && t.epsilon_l1 == 0.0);
        assert!(t.margin_l1 < -1e-3, "clearly outside: {t:?}");
        // Yet the three one-sided cones share the point (5, 4), strictly inside each: the paper's
        // cone-intersection test alone would accept this grasp.
        let p = Vec2::new(5.0, 4.0);
        for c in &grasp {
            let [right, left] = crate::cones::cone_edges(c.inward_normal, 0.5);
            let d = p - c.point;
            assert!(left.cross(d) > 0.0 && d.cross(right) > 0.0);
        }
    }

    #[test]
    fn two_antipodal_contacts_close_and_one_contact_never_does() {
        // Two-finger planar force closure exists with friction: squeeze a square across its middle.
        let pair = [contact(-1.0, 0.0, 1.0, 0.0), contact(1.0, 0.0, -1.0, 0.0)];
        let t = test(&pair, 0.5, Vec2::new(0.0, 0.0), 1.0);
        assert!(t.force_closure && t.rank == 3);
        let single = test(&pair[..1], 0.5, Vec2::new(0.0, 0.0), 1.0);
        assert!(!single.force_closure && single.rank == 2);
    }

    #[test]
    fn four_frictionless_contacts_can_close_a_square() {
        // Frictionless planar closure needs four contacts whose opposite pairs have torque sums of
        // opposite signs: left and right sum to -0.3, top and bottom to +1.
        let grasp = [
            contact(-1.0, -0.5, 1.0, 0.0),
            contact(0.5, -1.0, 0.0, 1.0),
            contact(1.0, -0.8, -1.0, 0.0),
            contact(-0.5, 1.0, 0.0, -1.0),
        ];
        let t = test(&grasp, 0.0, Vec2::new(0.0, 0.0), 1.0);
        assert!(t.force_closure, "{t:?}");
        // Torques of one sign only (a pinwheel) cannot resist the opposite torque.
        let pinwheel = [
            contact(-1.0, -0.5, 1.0, 0.0),
            contact(0.5, -1.0, 0.0, 1.0),
            contact(1.0, 0.5, -1.0, 0.0),
            contact(-0.5, 1.0, 0.0, -1.0),
        ];
        assert!(!test(&pinwheel, 0.0, Vec2::new(0.0, 0.0), 1.0).force_closure);
        // The same sides pushed through the centre have no torque at all: rank 2.
        let central = [
            contact(-1.0, 0.0, 1.0, 0.0),
            contact(0.0, -1.0, 0.0, 1.0),
            contact(1.0, 0.0, -1.0, 0.0),
            contact(0.0, 1.0, 0.0, -1.0),
        ];
        assert_eq!(test(&central, 0.0, Vec2::new(0.0, 0.0), 1.0).rank, 2);
    }

    #[test]
    fn contacts_all_on_one_side_give_a_flat_or_open_hull() {
        // Three contacts on the bottom side with the same normal: all six wrenches on one plane.
        let grasp = [
            contact(-0.5, 1.0, 0.0, -1.0),
            contact(0.0, 1.0, 0.0, -1.0),
            contact(0.5, 1.0, 0.0, -1.0),
        ];
        let t = test(&grasp, 0.4, Vec2::new(0.0, 0.0), 1.0);
        assert!(!t.force_closure && t.epsilon_l1 == 0.0);
        assert!(t.margin_l1 < 0.0);
    }

    #[test]
    fn many_wrenches_on_shared_facets_give_the_same_epsilon_as_the_three_contact_grasp() {
        // Repeating every contact of a closed grasp (and adding midpoints between copies) leaves the
        // hull unchanged: 4+ wrenches per facet and duplicates (tolerance 1e-12).
        let grasp = [
            contact(-1.0, 0.0, 1.0, 0.0),
            contact(1.0, 0.0, -1.0, 0.0),
            contact(0.0, 1.0, 0.0, -1.0),
        ];
        let base = test(&grasp, 0.5, Vec2::new(0.0, 0.0), 1.0);
        let mut many = Vec::new();
        for _ in 0..5 {
            many.extend_from_slice(&grasp);
        }
        let t = test(&many, 0.5, Vec2::new(0.0, 0.0), 1.0);
        assert!(t.force_closure);
        assert!((t.epsilon_l1 - base.epsilon_l1).abs() < 1e-12);
    }

    #[test]
    fn inputs_that_cannot_be_tested_are_typed_errors() {
        let c = contact(0.0, 0.0, 1.0, 0.0);
        let origin = Vec2::new(0.0, 0.0);
        assert_eq!(
            wrench_hull_test(&[], 0.5, origin, 1.0),
            Err(ClosureError::NoContacts)
        );
        let too_many = vec![c; MAX_CONTACTS + 1];
        assert_eq!(
            wrench_hull_test(&too_many, 0.5, origin, 1.0),
            Err(ClosureError::TooManyContacts {
                count: MAX_CONTACTS + 1,
                max: MAX_CONTACTS
            })
        );
        assert!(matches!(
            wrench_hull_test(&[c], -0.1, origin, 1.0),
            Err(ClosureError::InvalidFriction { .. })
        ));
        assert!(matches!(
            wrench_hull_test(&[c], f64::NAN, origin, 1.0),
            Err(ClosureError::InvalidFriction { .. })
        ));
        assert!(matches!(
            wrench_hull_test(&[c], 0.5, origin, 0.0),
            Err(ClosureError::InvalidTorqueScale { .. })
        ));
        assert!(matches!(
            wrench_hull_test(&[c], 0.5, Vec2::new(f64::INFINITY, 0.0), 1.0),
            Err(ClosureError::NonFiniteCom { .. })
        ));
        let zero_normal = contact(0.0, 0.0, 0.0, 0.0);
        assert!(matches!(
            wrench_hull_test(&[c, zero_normal], 0.5, origin, 1.0),
            Err(ClosureError::DegenerateNormal { index: 1, .. })
        ));
        let far = contact(1e300, 0.0, 0.0, 1.0);
        assert!(matches!(
            wrench_hull_test(&[c, far], 0.5, origin, 1e-300),
            Err(ClosureError::NonFiniteWrench { index: 1 })
        ));
        // The largest allowed number of contacts is accepted.
        let max = vec![c; MAX_CONTACTS];
        assert!(wrench_hull_test(&max, 0.5, origin, 1.0).is_ok());
    }

    #[test]
    fn normals_of_any_length_give_the_same_answer_as_unit_normals() {
        let unit = [
            contact(-1.0, 0.0, 1.0, 0.0),
            contact(1.0, 0.0, -1.0, 0.0),
            contact(0.0, 1.0, 0.0, -1.0),
        ];
        let long = [
            contact(-1.0, 0.0, 7.0, 0.0),
            contact(1.0, 0.0, -0.01, 0.0),
            contact(0.0, 1.0, 0.0, -3.0),
        ];
        let a = test(&unit, 0.5, Vec2::new(0.0, 0.0), 1.0);
        let b = test(&long, 0.5, Vec2::new(0.0, 0.0), 1.0);
        assert_eq!(a, b);
    }

    fn random_grasp(rng: &mut Rng, fingers: usize) -> (Vec<Contact>, Point2, f64) {
        let poly = random_polygon(rng);
        let at: Vec<(usize, f64)> = (0..fingers)
            .map(|_| (rng.below(poly.len()), rng.uniform(0.0, 1.0)))
            .collect();
        let com = crate::closure::test_shapes::centroid(&poly);
        (contacts_on_polygon(&poly, &at), com, torque_scale(&poly, com))
    }

    proptest! {
        #[test]
        fn epsilon_is_invariant_under_rigid_motions_and_uniform_scaling(
            seed in any::<u64>(), mu in 0.01f64..1.5, angle in -3.2f64..3.2,
            dx in -500.0f64..500.0, dy in -500.0f64..500.0, k in 0.01f64..100.0,
        ) {
            let mut rng = Rng::new(seed);
            let (grasp, com, rho) = random_grasp(&mut rng, 3);
            let base = test(&grasp, mu, com, rho);
            let shift = Vec2::new(dx, dy);
            let moved: Vec<Contact> = grasp.iter().map(|c| Contact {
                point: rotate(c.point, angle) + shift,
                inward_normal: rotate(c.inward_normal, angle),
            }).collect();
            let m = test(&moved, mu, rotate(com, angle) + shift, rho);
            let scaled: Vec<Contact> = grasp.iter().map(|c| Contact { point: c.point * k, ..*c }).collect();
            let s = test(&scaled, mu, com * k, rho * k);
            // Tolerance 1e-9 on epsilon (the inputs are O(100) px, rounded by the motion); the
            // decision may only differ inside the numerical band.
            for other in [m, s] {
                prop_assert!((other.epsilon_l1 - base.epsilon_l1).abs() < 1e-9
                    || base.margin_l1.abs() < 1e-9, "{base:?} vs {other:?}");
                prop_assert!(other.force_closure == base.force_closure || base.margin_l1.abs() < 1e-9);
            }
        }

        #[test]
        fn whether_a_grasp_closes_does_not_depend_on_the_torque_reference_or_scale(
            seed in any::<u64>(), mu in 0.0f64..1.5, dx in -300.0f64..300.0, dy in -300.0f64..300.0,
            k in 0.1f64..10.0,
        ) {
            // Moving com or rho maps the wrenches by an invertible linear map: positive spanning is
            // kept, epsilon is not.
            let mut rng = Rng::new(seed);
            let fingers = 3 + rng.below(3);
            let (grasp, com, rho) = random_grasp(&mut rng, fingers);
            let base = test(&grasp, mu, com, rho);
            let other = test(&grasp, mu, com + Vec2::new(dx, dy), rho * k);
            prop_assert!(other.force_closure == base.force_closure
                || base.margin_l1.abs() < 1e-9 || other.margin_l1.abs() < 1e-9, "{base:?} vs {other:?}");
        }

        #[test]
        fn a_plane_witness_of_openness_is_never_contradicted_by_the_full_test(
            seed in any::<u64>(), mu in 0.0f64..1.5,
        ) {
            // Every one of the 20 triples asked: a `true` must mean the scan says open too, and an
            // open grasp has at least one witness among them (its separating facet, unless flat
            // or rank-deficient).
            let mut rng = Rng::new(seed);
            let (grasp, com, rho) = random_grasp(&mut rng, 3);
            let grasp: [Contact; 3] = [grasp[0], grasp[1], grasp[2]];
            let full = test(&grasp, mu, com, rho);
            let mut witnesses = 0;
            for i in 0..6 {
                for j in i + 1..6 {
                    for k in j + 1..6 {
                        // Any order of the triple: the plane is built from the sorted one.
                        if open_by_plane_of(&grasp, mu, com, rho, [k, i, j]) == Ok(true) {
                            witnesses += 1;
                        }
                    }
                }
            }
            prop_assert!(witnesses == 0 || !full.force_closure, "{witnesses} witnesses, {full:?}");
            prop_assert!(full.force_closure || full.rank < 3 || witnesses > 0, "open without witness: {full:?}");
        }

        #[test]
        fn three_frictionless_fingers_never_close(seed in any::<u64>()) {
            let mut rng = Rng::new(seed);
            let (grasp, com, rho) = random_grasp(&mut rng, 3);
            prop_assert!(!test(&grasp, 0.0, com, rho).force_closure);
        }

        #[test]
        fn closure_is_monotone_in_friction(seed in any::<u64>(), mu in 0.0f64..1.5, extra in 0.0f64..1.0) {
            let mut rng = Rng::new(seed);
            let fingers = 3 + rng.below(3);
            let (grasp, com, rho) = random_grasp(&mut rng, fingers);
            let low = test(&grasp, mu, com, rho);
            let high = test(&grasp, mu + extra, com, rho);
            prop_assert!(!low.force_closure || high.force_closure || low.margin_l1 < 1e-9);
        }

        #[test]
        fn epsilon_equals_the_smallest_support_value_over_all_triple_normals(
            seed in any::<u64>(), mu in 0.05f64..1.5, fingers in 3usize..6,
        ) {
            // Independent formula, no side classification: with the origin inside, every unit u has
            // support h(u) = max_k u . w_k >= epsilon, with equality at facet normals, and every
            // facet normal is the normal of some triple. So epsilon = min over triples and both
            // signs of h(+-u) (tolerance 1e-9).
            let mut rng = Rng::new(seed);
            let (grasp, com, rho) = random_grasp(&mut rng, fingers);
            let t = test(&grasp, mu, com, rho);
            if t.force_closure {
                let mut w = Vec::new();
                for c in &grasp {
                    w.extend_from_slice(&contact_wrenches(c.point, c.inward_normal, mu, com, rho));
                }
                let mut smallest = f64::INFINITY;
                for i in 0..w.len() {
                    for j in i + 1..w.len() {
                        for k in j + 1..w.len() {
                            let n = (w[j] - w[i]).cross(w[k] - w[i]);
                            if n.norm() < 1e-9 {
                                continue;
                            }
                            let u = n.scale(1.0 / n.norm());
                            for u in [u, u.scale(-1.0)] {
                                let support = w.iter().fold(f64::NEG_INFINITY, |m, x| m.max(u.dot(*x)));
                                smallest = smallest.min(support);
                            }
                        }
                    }
                }
                prop_assert!((smallest - t.epsilon_l1).abs() < 1e-9, "{smallest} vs {t:?}");
            }
        }

        #[test]
        fn epsilon_is_the_radius_of_a_ball_about_the_origin_inside_the_hull(seed in any::<u64>(), mu in 0.05f64..1.5) {
            // For a closed grasp, every direction d has a wrench with d . w >= epsilon (support
            // function) and some facet direction attains it; check the first on 64 directions
            // (tolerance 1e-12).
            let mut rng = Rng::new(seed);
            let (grasp, com, rho) = random_grasp(&mut rng, 3);
            let t = test(&grasp, mu, com, rho);
            if t.force_closure {
                let mut w = Vec::new();
                for c in &grasp {
                    w.extend_from_slice(&contact_wrenches(c.point, c.inward_normal, mu, com, rho));
                }
                for _ in 0..64 {
                    let d = Wrench::new(rng.normal(), rng.normal(), rng.normal());
                    let d = d.scale(1.0 / d.norm());
                    let support = w.iter().fold(f64::NEG_INFINITY, |m, x| m.max(d.dot(*x)));
                    prop_assert!(support >= t.epsilon_l1 - 1e-12);
                }
            }
        }
    }
}
