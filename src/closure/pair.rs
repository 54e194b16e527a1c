//! Two-finger force closure in closed form (docs/method.md section 4, "Two fingers"): two point
//! contacts with friction close iff the line joining them lies strictly inside both friction cones.
//!
//! With d = c_b - c_a, unit inward normals n_a, n_b and half-angle atan(mu), the grasp is
//! force-closure iff one of the two **grips** holds:
//!
//! ```text
//! pinch:   angle(d, n_a) < atan(mu)  and  angle(-d, n_b) < atan(mu)   (fingers push towards each other)
//! spread:  angle(-d, n_a) < atan(mu) and  angle(d, n_b) < atan(mu)    (fingers push apart)
//! ```
//!
//! Coincident contacts never close. The pinch is what a parallel jaw does when it closes; the
//! spread pushes outwards, as fingers inside a ring do, and needs contacts on faces that look at
//! each other from inside the object's hull (never on a convex object). The proof: two forces in
//! equilibrium are equal, opposite and collinear, so both lie along the contact line; the grasp
//! closes iff both can point along it strictly inside their cones, which makes the four primitive
//! wrenches positively span R^3 (method.md). Each angle test is exact arithmetic, without trigonometry:
//! angle(v, n) < atan(mu) iff |v x n| < mu (v . n).
//!
//! [`pair_min_friction`] is the closed form of [`min_friction`](fn@super::min_friction) for two contacts, and
//! [`pair_epsilon_l1`] is the hull test's epsilon (the hull test is the ground truth; the cross-check
//! against it is in this file's tests).

use super::{ClosureError, Contact, wrench_hull_test};
use crate::geometry::{Point2, Vec2};
use serde::Serialize;

/// Which way two closing fingers push along the line c_a c_b.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PairGrip {
    /// Finger a pushes along c_b - c_a and finger b along c_a - c_b: a closing parallel jaw.
    Pinch,
    /// Finger a pushes along c_a - c_b and finger b along c_b - c_a: an opening jaw, fingers between
    /// the contacts.
    Spread,
}

/// The grip that makes `a` and `b` force-closure at friction `mu`, or `None` when neither does
/// (module doc). Coincident contacts, normals of zero length and non-finite input give `None`.
///
/// ```
/// use graspd::closure::{Contact, PairGrip, pair_grip};
/// use graspd::geometry::Vec2;
/// // The top and bottom sides of a bar, y down: the top's inward normal points down the screen.
/// let top = Contact { point: Vec2::new(0.0, 0.0), inward_normal: Vec2::new(0.0, 1.0) };
/// let bottom = Contact { point: Vec2::new(1.0, 10.0), inward_normal: Vec2::new(0.0, -1.0) };
/// assert_eq!(pair_grip(&top, &bottom, 0.5), Some(PairGrip::Pinch)); // 1 px off: tan = 0.1 < 0.5
/// assert_eq!(pair_grip(&top, &bottom, 0.05), None);
/// ```
pub fn pair_grip(a: &Contact, b: &Contact, mu: f64) -> Option<PairGrip> {
    let d = b.point - a.point;
    if inside_cone(d, a.inward_normal, mu) && inside_cone(-d, b.inward_normal, mu) {
        Some(PairGrip::Pinch)
    } else if inside_cone(-d, a.inward_normal, mu) && inside_cone(d, b.inward_normal, mu) {
        Some(PairGrip::Spread)
    } else {
        None
    }
}

/// Whether two contacts are force-closure at friction `mu`: [`pair_grip`] found a grip. Agrees
/// with [`wrench_hull_test`] on the two contacts outside its numerical band.
pub fn pair_closes(a: &Contact, b: &Contact, mu: f64) -> bool {
    pair_grip(a, b, mu).is_some()
}

/// Whether the two contacts close by a pinch (fingers pushing towards each other), the grip of a
/// closing parallel jaw: angle(c_b - c_a, n_a) and angle(c_a - c_b, n_b) both below atan(mu).
pub fn pair_pinches(a: &Contact, b: &Contact, mu: f64) -> bool {
    pair_grip(a, b, mu) == Some(PairGrip::Pinch)
}

/// v strictly inside the open cone of half-angle atan(mu) about n (n of any length > 0):
/// |v x n| < mu (v . n). False for v = 0, n = 0 or NaN.
fn inside_cone(v: Vec2, n: Vec2, mu: f64) -> bool {
    v.cross(n).abs() < mu * v.dot(n)
}

/// Ferrari-Canny epsilon (L1) of the pair: exactly [`wrench_hull_test`]'s on the two contacts
/// (0 when they are not force-closure), with its errors for inputs it cannot test.
pub fn pair_epsilon_l1(
    a: &Contact,
    b: &Contact,
    mu: f64,
    com: Point2,
    rho: f64,
) -> Result<f64, ClosureError> {
    wrench_hull_test(&[*a, *b], mu, com, rho).map(|t| t.epsilon_l1)
}

/// The smallest friction coefficient at which the pair is force-closure, in closed form: the tan of
/// the larger of the two angles between the contact line and the inward normals, for the better of
/// the two grips. The pair closes for every mu above it and not at it (the cones are open).
///
/// `None` (never closes, for any finite mu) when neither grip is possible: for the pinch, a normal
/// points away from the other contact or along the contact line's perpendicular
/// ((c_b - c_a) . n_a <= 0 or (c_a - c_b) . n_b <= 0); for the spread, the same with the signs
/// swapped; also for coincident contacts, normals of zero length and non-finite input. `Some(0.0)`
/// when both normals lie exactly along the contact line (frictionless closure is impossible with
/// two fingers, which is why the threshold itself is excluded).
///
/// ```
/// use graspd::closure::{Contact, pair_min_friction};
/// use graspd::geometry::Vec2;
/// let top = Contact { point: Vec2::new(0.0, 0.0), inward_normal: Vec2::new(0.0, 1.0) };
/// let bottom = Contact { point: Vec2::new(1.0, 10.0), inward_normal: Vec2::new(0.0, -1.0) };
/// assert!((pair_min_friction(&top, &bottom).unwrap() - 0.1).abs() < 1e-15);
/// ```
pub fn pair_min_friction(a: &Contact, b: &Contact) -> Option<f64> {
    let d = b.point - a.point;
    let pinch = grip_threshold(d, a.inward_normal, -d, b.inward_normal);
    let spread = grip_threshold(-d, a.inward_normal, d, b.inward_normal);
    match (pinch, spread) {
        (Some(p), Some(s)) => Some(p.min(s)),
        (p, s) => p.or(s),
    }
}

/// max(tan angle(u, n_a), tan angle(v, n_b)), or None when an angle is at least 90 degrees.
fn grip_threshold(u: Vec2, n_a: Vec2, v: Vec2, n_b: Vec2) -> Option<f64> {
    let tan = |w: Vec2, n: Vec2| {
        let along = w.dot(n);
        (along > 0.0).then(|| w.cross(n).abs() / along)
    };
    let t = tan(u, n_a)?.max(tan(v, n_b)?);
    t.is_finite().then_some(t)
}

#[cfg(test)]
mod tests {
    use super::super::min_friction;
    use super::super::test_shapes::{
        Rng, centroid, contacts_on_polygon, random_polygon, rotate, torque_scale,
    };
    use super::*;
    use crate::closure::test_shapes::contact;

    /// The w x h rectangle [0, w] x [0, h], ccw as displayed (y down).
    fn rectangle(w: f64, h: f64) -> Vec<Point2> {
        vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(0.0, h),
            Vec2::new(w, h),
            Vec2::new(w, 0.0),
        ]
    }

    /// epsilon (L1) of the midpoints of a w x h rectangle's long sides (w >= h), com at the centre,
    /// rho = half the diagonal: mu h / sqrt(w^2 + (2 + mu^2) h^2) (docs/method.md, "Two fingers").
    fn rectangle_epsilon(w: f64, h: f64, mu: f64) -> f64 {
        mu * h / (w * w + (2.0 + mu * mu) * h * h).sqrt()
    }

    #[test]
    fn facing_contacts_on_a_rectangles_long_sides_close_for_any_positive_friction() {
        let (w, h) = (120.0, 40.0);
        let poly = rectangle(w, h);
        let (com, rho) = (Vec2::new(w / 2.0, h / 2.0), (w * w + h * h).sqrt() / 2.0);
        for mu in [1e-3, 0.1, 0.5, 2.0] {
            for s in [0.1, 0.3, 0.5, 0.9] {
                // Side 3 runs along y = 0 (the top), side 1 along y = h (the bottom), opposite ways.
                let c = contacts_on_polygon(&poly, &[(3, 1.0 - s), (1, s)]);
                assert_eq!(c[0].point.x, c[1].point.x, "facing contacts");
                assert_eq!(pair_grip(&c[0], &c[1], mu), Some(PairGrip::Pinch));
                assert_eq!(pair_min_friction(&c[0], &c[1]), Some(0.0));
                let hull = wrench_hull_test(&c, mu, com, rho).unwrap();
                assert!(hull.force_closure, "mu {mu}, s {s}: margin {}", hull.margin_l1);
            }
            let c = contacts_on_polygon(&poly, &[(3, 0.5), (1, 0.5)]);
            let eps = pair_epsilon_l1(&c[0], &c[1], mu, com, rho).unwrap();
            let closed_form = rectangle_epsilon(w, h, mu);
            assert!(
                (eps - closed_form).abs() < 1e-9,
                "mu {mu}: hull {eps}, closed form {closed_form}"
            );
        }
        assert!(!pair_closes(
            &contact(5.0, 0.0, 0.0, 1.0),
            &contact(5.0, h, 0.0, -1.0),
            0.0
        ));
    }

    #[test]
    fn antipodal_points_of_a_disc_close_and_others_only_with_enough_friction() {
        // A 64-gon approximating a disc of radius 100: contact k at angle 2 pi k / 64, normal inwards.
        let (r, centre) = (100.0, Vec2::new(300.0, 200.0));
        let at = |angle: f64| {
            let radial = Vec2::new(angle.cos(), angle.sin());
            Contact {
                point: centre + radial * r,
                inward_normal: -radial,
            }
        };
        for k in 0..16 {
            let angle = std::f64::consts::TAU * k as f64 / 16.0;
            let (a, b) = (at(angle), at(angle + std::f64::consts::PI));
            assert!(pair_pinches(&a, &b, 1e-6), "antipodal pair at {angle} rad");
            assert!(pair_min_friction(&a, &b).unwrap() < 1e-12);
            assert!(wrench_hull_test(&[a, b], 0.2, centre, r).unwrap().force_closure);
            // Points pi - delta apart on the circle: the chord makes delta / 2 with both normals.
            let delta = 0.4;
            let c = at(angle + std::f64::consts::PI - delta);
            let threshold = (delta / 2.0).tan();
            assert!((pair_min_friction(&a, &c).unwrap() - threshold).abs() < 1e-12);
            assert!(!pair_closes(&a, &c, threshold * (1.0 - 1e-9)));
            assert!(pair_closes(&a, &c, threshold * (1.0 + 1e-9)));
        }
    }

    /// Points of an equilateral triangle's sides: no pair closes below tan 30 degrees, whichever two
    /// sides (a side with itself never closes: both normals are equal).
    #[test]
    fn no_pair_of_points_on_an_equilateral_triangle_closes_below_tan_30_degrees() {
        let tri = crate::closure::test_shapes::regular_polygon(3, 100.0, Vec2::new(200.0, 200.0));
        let tan30 = (30f64).to_radians().tan();
        let steps = 200;
        let grid: Vec<(usize, f64)> = (0..3)
            .flat_map(|side| (0..=steps).map(move |k| (side, k as f64 / steps as f64)))
            .collect();
        let contacts = contacts_on_polygon(&tri, &grid);
        let (com, rho) = (centroid(&tri), torque_scale(&tri, centroid(&tri)));
        let mut closing_above = 0;
        for (i, a) in contacts.iter().enumerate() {
            for b in &contacts[i + 1..] {
                assert!(!pair_closes(a, b, tan30 - 1e-6), "{a:?} {b:?}");
                closing_above += usize::from(pair_closes(a, b, tan30 + 1e-3));
            }
        }
        assert!(closing_above > 0);
        // One of them, checked by the hull: a corner's two sides near the corner, the chord
        // perpendicular to the corner's bisector, makes 30 degrees with both normals.
        let near_corner = contacts_on_polygon(&tri, &[(0, 0.1), (2, 0.9)]);
        assert!(pair_closes(&near_corner[0], &near_corner[1], tan30 + 1e-3));
        let hull = wrench_hull_test(&near_corner, tan30 + 1e-3, com, rho).unwrap();
        assert!(hull.force_closure);
        assert!(
            !wrench_hull_test(&near_corner, tan30 - 1e-6, com, rho)
                .unwrap()
                .force_closure
        );
    }

    /// Two contacts at random points of random polygons' sides (often non-convex: spread grips occur),
    /// com at the centroid, rho the largest vertex distance, mu uniform in (0, 1.5).
    fn random_pair(rng: &mut Rng) -> ([Contact; 2], f64, Point2, f64) {
        let poly = random_polygon(rng);
        let at = [
            (rng.below(poly.len()), rng.uniform(0.0, 1.0)),
            (rng.below(poly.len()), rng.uniform(0.0, 1.0)),
        ];
        let c = contacts_on_polygon(&poly, &at);
        let com = centroid(&poly);
        (
            [c[0], c[1]],
            rng.uniform(1e-6, 1.5),
            com,
            torque_scale(&poly, com),
        )
    }

    /// Pairs whose hull margin is within this of zero (the force-closure boundary) may be decided
    /// either way and are skipped (counted).
    const BAND: f64 = 1e-9;

    #[test]
    fn pair_test_agrees_with_the_wrench_hull_on_ten_thousand_random_pairs() {
        let mut rng = Rng::new(0x7061_6972);
        let (mut pinch, mut spread, mut open, mut borderline) = (0, 0, 0, 0);
        for trial in 0..10_000 {
            let (c, mu, com, rho) = random_pair(&mut rng);
            let hull = wrench_hull_test(&c, mu, com, rho).unwrap();
            if hull.margin_l1.abs() < BAND {
                borderline += 1;
                continue;
            }
            let grip = pair_grip(&c[0], &c[1], mu);
            assert_eq!(
                grip.is_some(),
                hull.force_closure,
                "trial {trial}: {c:?} mu {mu} {hull:?}"
            );
            match grip {
                Some(PairGrip::Pinch) => pinch += 1,
                Some(PairGrip::Spread) => spread += 1,
                None => open += 1,
            }
            let eps = pair_epsilon_l1(&c[0], &c[1], mu, com, rho).unwrap();
            assert_eq!(eps, hull.epsilon_l1);
        }
        eprintln!("pinch {pinch}, spread {spread}, open {open}, borderline (skipped) {borderline}");
        // Spread grips need two faces looking at each other from inside the hull: rare here, and
        // tested on their own (a U-shape's inner faces).
        assert!(
            pinch >= 500 && open >= 500 && spread >= 1,
            "{pinch} {spread} {open}"
        );
        assert!(borderline <= 200, "{borderline} borderline");
    }

    #[test]
    fn closed_form_min_friction_matches_the_bracketing_one_on_random_pairs() {
        let mut rng = Rng::new(0x6d75_3261);
        let (mut finite, mut never) = (0, 0);
        for trial in 0..2_000 {
            let (c, _, com, rho) = random_pair(&mut rng);
            let closed_form = pair_min_friction(&c[0], &c[1]);
            let bracketed = min_friction(&c, com, rho).unwrap();
            match (closed_form, bracketed) {
                // min_friction stops at MIN_FRICTION_SEARCH_MAX = 1000.
                (Some(t), None) if t > 999.0 => never += 1,
                (None, None) => never += 1,
                // The bracketing stops at a relative width of 1e-7 (MIN_FRICTION_REL_TOL) and returns
                // its closed end, which the hull test's band puts a little above the exact
                // threshold where the margin grows slowly: 1e-6 relative, never below. Beyond
                // mu = 20 (half-angle 87 degrees) the edges' wrenches have length ~mu and the
                // band widens: 1e-4 relative there.
                (Some(t), Some(m)) => {
                    let relative = if t <= 20.0 { 1e-6 } else { 1e-4 };
                    let close = (t - m).abs() <= relative * t.max(1.0) && m >= t - 1e-12 * t.max(1.0);
                    assert!(close, "trial {trial}: closed {t}, bracketed {m}");
                    finite += 1;
                }
                (t, m) => panic!("trial {trial}: closed form {t:?}, bracketed {m:?}, {c:?}"),
            }
        }
        assert!(finite >= 500 && never >= 200, "{finite} finite, {never} never");
    }

    #[test]
    fn a_pair_closes_alike_after_any_rigid_motion() {
        let mut rng = Rng::new(17);
        for _ in 0..500 {
            let (c, _, _, _) = random_pair(&mut rng);
            let angle = rng.uniform(0.0, std::f64::consts::TAU);
            let shift = Vec2::new(rng.uniform(-50.0, 50.0), rng.uniform(-50.0, 50.0));
            let moved = c.map(|k| Contact {
                point: rotate(k.point, angle) + shift,
                inward_normal: rotate(k.inward_normal, angle),
            });
            let (before, after) = (
                pair_min_friction(&c[0], &c[1]),
                pair_min_friction(&moved[0], &moved[1]),
            );
            match (before, after) {
                (Some(x), Some(y)) => assert!((x - y).abs() <= 1e-6 * x.max(1.0)),
                (x, y) => assert_eq!(x.is_some(), y.is_some()),
            }
        }
    }

    #[test]
    fn the_inner_faces_of_a_u_shape_close_by_spreading_apart() {
        // Arms x in [0, 20] and [60, 80], y in [0, 100], joined by the base y in [80, 100] (y down).
        let left_inner = contact(20.0, 40.0, -1.0, 0.0);
        let right_inner = contact(60.0, 42.0, 1.0, 0.0);
        assert_eq!(pair_grip(&left_inner, &right_inner, 0.2), Some(PairGrip::Spread));
        assert!(!pair_pinches(&left_inner, &right_inner, 0.2));
        let (com, rho) = (Vec2::new(40.0, 70.0), 80.0);
        assert!(
            wrench_hull_test(&[left_inner, right_inner], 0.2, com, rho)
                .unwrap()
                .force_closure
        );
        assert!((pair_min_friction(&left_inner, &right_inner).unwrap() - 0.05).abs() < 1e-12);
    }

    #[test]
    fn coincident_or_degenerate_contacts_never_close() {
        let a = contact(1.0, 1.0, 0.0, 1.0);
        assert!(!pair_closes(&a, &contact(1.0, 1.0, 0.0, -1.0), 10.0));
        assert_eq!(pair_min_friction(&a, &contact(1.0, 1.0, 0.0, -1.0)), None);
        assert!(!pair_closes(&a, &contact(1.0, 5.0, 0.0, 0.0), 10.0));
        assert!(!pair_closes(&a, &contact(1.0, 5.0, 0.0, -1.0), f64::NAN));
        assert_eq!(pair_min_friction(&a, &contact(f64::NAN, 5.0, 0.0, -1.0)), None);
        assert!(pair_epsilon_l1(&a, &contact(1.0, 5.0, 0.0, -1.0), -1.0, a.point, 1.0).is_err());
    }
}
