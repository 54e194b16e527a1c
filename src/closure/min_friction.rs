//! The smallest friction coefficient that closes a grasp: for three contacts, the root of the
//! wrench determinant at which the last supporting plane through the origin disappears, confirmed by
//! the exact hull test on both sides; otherwise (and whenever that confirmation fails) regula falsi
//! on the exact hull test.
//!
//! Closure is monotone in mu: the cone of coefficient mu1 lies inside the cone of any mu2 > mu1, and
//! the wrench of a contact force is linear in the force, so every wrench the mu1 grasp can apply the
//! mu2 grasp can too. The set of closing mu is therefore an interval (mu*, infinity) (open: at mu*
//! the origin sits on a facet), and bracketing on [0, [`MIN_FRICTION_SEARCH_MAX`]] finds mu* to
//! [`MIN_FRICTION_TOL`].
//!
//! **Three contacts in closed form.** With unit normal n_i and t_i = n_i turned by +90 degrees, the
//! primitive wrenches are w_i+-(mu) = A_i +- mu B_i, A_i = (n_i, r_i x n_i / rho), B_i = (t_i, r_i x
//! t_i / rho) (edges n +- mu t are positive multiples of the unit ones, which changes no sign
//! below). The grasp is open at mu iff some plane through the origin has all six wrenches on one
//! side (a nonzero nu with nu . w >= 0 for all). That dual cone shrinks as mu grows and vanishes
//! at mu*, where its last ray is orthogonal to three wrenches, so det(w_a, w_b, w_c)(mu*) = 0 for
//! some triple: a cubic in mu when the triple takes one edge of each contact, and
//! -2 mu det(A_i, B_i, w_j) (linear after the factor mu) when it takes both edges of contact i.
//! A root r with a supporting plane (nu orthogonal to the triple, all six wrenches on one side)
//! is at most mu* (the grasp is open there), and mu* itself is such a root, so mu* is the largest
//! supported root. Rounding near ties can spoil that choice, so the answer is only taken when the
//! hull test confirms it: open just below, closed just above, within the tolerance.

use super::hull::open_by_plane_of;
use super::wrench::{Wrench, primitive_wrench};
use super::{ClosureError, Contact, wrench_hull_test};
use crate::cones::unit_normal;
use crate::geometry::{Point2, Vec2};

/// Bisection stops when the bracket is narrower than this (absolute, in mu). 1e-10.
pub const MIN_FRICTION_TOL: f64 = 1e-10;

/// [`min_friction_below`] also stops once the bracket is this small relative to its upper end:
/// 1e-7, far finer than any friction coefficient is known, and worth a third of the planner's
/// hull tests against 1e-9.
pub const MIN_FRICTION_REL_TOL: f64 = 1e-7;

/// The largest mu tried (half-angle 89.94 degrees): a grasp still open there is reported as never
/// closing. 1000.
pub const MIN_FRICTION_SEARCH_MAX: f64 = 1e3;

/// The smallest mu for which `contacts` are force-closure, or `Ok(None)` when they are not even at
/// [`MIN_FRICTION_SEARCH_MAX`] (e.g. all normals in one half-plane). `Ok(Some(0.0))` when they close
/// without friction (possible with four or more contacts).
///
/// The value returned is the upper end of the final bracket: the grasp is force-closure at it, and
/// the true threshold lies at most [`MIN_FRICTION_TOL`] below it (measured against the hull test,
/// whose own boundary band is [`super::hull::BOUNDARY_TOL`] in epsilon).
pub fn min_friction(contacts: &[Contact], com: Point2, rho: f64) -> Result<Option<f64>, ClosureError> {
    let closes = |mu: f64| wrench_hull_test(contacts, mu, com, rho).map(|t| t.force_closure);
    if closes(0.0)? {
        return Ok(Some(0.0));
    }
    let at_max = wrench_hull_test(contacts, MIN_FRICTION_SEARCH_MAX, com, rho)?;
    if !at_max.force_closure {
        return Ok(None);
    }
    min_friction_below(contacts, com, rho, MIN_FRICTION_SEARCH_MAX, at_max.margin_l1).map(Some)
}

/// [`min_friction`] for contacts known to close at `closed_mu` with hull-test margin
/// `closed_margin` there (the caller has just tested it), and not at 0, as with three fingers: the
/// threshold in (0, closed_mu], to [`MIN_FRICTION_TOL`] or [`MIN_FRICTION_REL_TOL`] of it,
/// whichever is larger.
///
/// Three contacts: the closed-form candidate of the module doc, accepted when the hull test says
/// open at 0.1 tolerance below it and closed at 0.9 tolerance above it (one hull test above, and
/// below usually just the plane of the candidate's triple, which proves openness on its own; the
/// bracket is then already narrow enough), or, within the hull test's rounding band, open and
/// closed at two successive offsets above it that double from there. Otherwise, and for other
/// contact counts, the bracket (narrowed by whatever those tests showed) goes to [`regula_falsi`].
/// The offsets lean upwards because the hull test's band puts its switch point a little above the
/// exact threshold: where the margin grows slowly (mu* near 0, e.g. every triplet of a regular
/// polygon, whose normals all meet at the centre) 0.4 tolerance above was still open for 38 % of
/// the 40-gon's grasps, 0.9 for none.
pub fn min_friction_below(
    contacts: &[Contact],
    com: Point2,
    rho: f64,
    closed_mu: f64,
    closed_margin: f64,
) -> Result<f64, ClosureError> {
    let margin = |mu: f64| wrench_hull_test(contacts, mu, com, rho).map(|t| (t.force_closure, t.margin_l1));
    let mut bracket = Bracket {
        open: 0.0,
        m_open: None,
        closed: closed_mu,
        m_closed: closed_margin,
    };
    if let Some((candidate, triple)) = three_contact_threshold(contacts, com, rho, closed_mu) {
        let tolerance = MIN_FRICTION_TOL.max(MIN_FRICTION_REL_TOL * candidate);
        // Above the candidate until the hull test calls the grasp closed: within the test's
        // rounding band a grasp with a tiny positive margin still counts as open (mu* near 0, where
        // the margin grows slowly), so the offset doubles, a few times at most.
        let mut offset = 0.9 * tolerance;
        for _ in 0..CANDIDATE_STEPS {
            let mu = candidate + offset;
            if mu >= bracket.closed {
                break;
            }
            let (closes, m) = margin(mu)?;
            bracket.narrow(mu, closes, m);
            if closes {
                break;
            }
            offset *= 2.0;
        }
        // Below, unless a test above has already found the grasp open. The candidate's own
        // triple usually supports the hull there, which proves it open without the other 19
        // planes; its margin is then measured only if regula falsi needs it.
        let below = candidate - 0.1 * tolerance;
        if bracket.m_open.is_none() && below > 0.0 && below < bracket.closed {
            let three: Option<&[Contact; 3]> = contacts.try_into().ok();
            if three.is_some_and(|c| open_by_plane_of(c, below, com, rho, triple).unwrap_or(false)) {
                bracket.open = below;
            } else {
                let (closes, m) = margin(below)?;
                bracket.narrow(below, closes, m);
            }
        }
        // What regula falsi would return at once.
        if bracket.closed - bracket.open <= MIN_FRICTION_TOL.max(MIN_FRICTION_REL_TOL * bracket.closed) {
            return Ok(bracket.closed);
        }
    }
    let m_open = match bracket.m_open {
        Some(m) => m,
        None => margin(bracket.open)?.1,
    };
    regula_falsi(&margin, bracket.open, m_open, bracket.closed, bracket.m_closed)
}

/// Tests above the closed-form candidate, at offsets doubling from 0.9 tolerance, before the rest is
/// left to regula falsi.
const CANDIDATE_STEPS: usize = 6;

/// What the hull tests have shown so far: open at `open` (margin `m_open`, when measured), closed
/// at `closed` with margin `m_closed`.
struct Bracket {
    open: f64,
    m_open: Option<f64>,
    closed: f64,
    m_closed: f64,
}

impl Bracket {
    fn narrow(&mut self, mu: f64, closes: bool, m: f64) {
        if closes {
            self.closed = mu;
            self.m_closed = m.max(f64::MIN_POSITIVE);
        } else {
            self.open = mu;
            self.m_open = Some(m.min(0.0));
        }
    }
}

/// The threshold in (open, closed], open at `open` with margin `m_open` and closed at `closed` with
/// margin `m_closed`, to the tolerance of [`min_friction_below`]: the upper end of the final bracket.
///
/// The bracket is narrowed by the Illinois variant of regula falsi on the hull test's signed
/// margin, which is continuous in mu and crosses zero at the threshold; whenever two steps in a
/// row have not halved the bracket, the next one is a plain bisection, so the bracket at least
/// halves every three tests even where the margin is far from linear. About 11 hull tests from
/// [0, mu] on the hammer's valid grasps, instead of bisection's 44.
fn regula_falsi(
    margin: &dyn Fn(f64) -> Result<(bool, f64), ClosureError>,
    open: f64,
    m_open: f64,
    closed: f64,
    m_closed: f64,
) -> Result<f64, ClosureError> {
    let (mut open, mut closed, mut m_open, mut m_closed) = (open, closed, m_open, m_closed);
    let mut side = 0i8;
    let mut width_two_steps_ago = f64::INFINITY;
    let mut width_one_step_ago = closed - open;
    for _ in 0..200 {
        let width = closed - open;
        let tolerance = MIN_FRICTION_TOL.max(MIN_FRICTION_REL_TOL * closed);
        if width <= tolerance {
            break;
        }
        let stalled = width > 0.5 * width_two_steps_ago;
        width_two_steps_ago = width_one_step_ago;
        width_one_step_ago = width;
        let secant = open + width * (-m_open) / (m_closed - m_open);
        let usable = secant > open && secant < closed && m_open <= 0.0 && m_closed > 0.0;
        // The hull test calls a grasp closed only beyond a small numerical band, so the margin's
        // root sits just below the open/closed boundary: a secant step within the tolerance of an
        // end is moved half a tolerance inside (as in Dekker's method), so that the next test can
        // close the bracket instead of creeping towards the root from the open side.
        let mid = if stalled || !usable {
            0.5 * (open + closed)
        } else {
            secant.clamp(open + 0.5 * tolerance, closed - 0.5 * tolerance)
        };
        if mid <= open || mid >= closed {
            break;
        }
        let (closes, m) = margin(mid)?;
        if closes {
            closed = mid;
            m_closed = m.max(f64::MIN_POSITIVE);
            if side == 1 {
                m_open *= 0.5;
            }
            side = 1;
        } else {
            open = mid;
            m_open = m.min(0.0);
            if side == -1 {
                m_closed *= 0.5;
            }
            side = -1;
        }
    }
    Ok(closed)
}

/// A wrench on one side of a plane within this, relative to |nu| times the largest wrench, counts
/// as supported by it (ties near the threshold are settled by the hull test afterwards). 1e-9.
const SUPPORT_TOL: f64 = 1e-9;

/// The closed-form threshold of three contacts (module doc): the largest root in (0, `max_mu`) of a
/// triple's wrench determinant at which a plane through the origin supports all six wrenches.
/// None for other contact counts, degenerate normals, or when no root qualifies.
fn three_contact_threshold(
    contacts: &[Contact],
    com: Point2,
    rho: f64,
    max_mu: f64,
) -> Option<(f64, [usize; 3])> {
    let [c0, c1, c2] = contacts else {
        return None;
    };
    let basis = |c: &Contact| -> Option<[Wrench; 2]> {
        let n = unit_normal(c.inward_normal)?;
        let t = Vec2::new(-n.y, n.x);
        Some([
            primitive_wrench(c.point, n, com, rho),
            primitive_wrench(c.point, t, com, rho),
        ])
    };
    let [a, b]: [[Wrench; 3]; 2] = {
        let (b0, b1, b2) = (basis(c0)?, basis(c1)?, basis(c2)?);
        [[b0[0], b1[0], b2[0]], [b0[1], b1[1], b2[1]]]
    };
    if ![a, b].iter().flatten().all(|w| w.is_finite()) {
        return None;
    }
    // Wrench k = 2 i + e: contact i, edge n + mu t (e = 0) or n - mu t (e = 1).
    let wrench = |k: usize, mu: f64| {
        let s = if k.is_multiple_of(2) { mu } else { -mu };
        add(a[k / 2], b[k / 2].scale(s))
    };
    let det = |u: Wrench, v: Wrench, w: Wrench| u.dot(v.cross(w));
    let supported = |mu: f64, triple: [usize; 3]| {
        let w: [Wrench; 6] = std::array::from_fn(|k| wrench(k, mu));
        let [p, q, r] = triple.map(|k| w[k]);
        let nu = [p.cross(q), q.cross(r), r.cross(p)]
            .into_iter()
            .max_by(|x, y| x.norm().total_cmp(&y.norm()))
            .unwrap_or(Wrench::ZERO);
        let scale = nu.norm() * w.iter().map(|x| x.norm()).fold(0.0, f64::max);
        if scale.is_nan() || scale <= 0.0 {
            return false;
        }
        let side: [f64; 6] = std::array::from_fn(|k| nu.dot(w[k]) / scale);
        side.iter().all(|&d| d >= -SUPPORT_TOL) || side.iter().all(|&d| d <= SUPPORT_TOL)
    };
    // Every root in (0, max_mu) with its triple; the largest supported one is the answer.
    let mut roots = [(0.0, [0usize; 3]); 30];
    let mut n_roots = 0;
    let mut consider = |root: f64, triple: [usize; 3]| {
        if root > 0.0 && root < max_mu && n_roots < roots.len() {
            roots[n_roots] = (root, triple);
            n_roots += 1;
        }
    };
    // One edge of each contact: det(A_0 + s_0 mu B_0, ...) expanded in powers of mu. The terms are
    // the eight determinants below times signs (negating a column negates a determinant exactly),
    // so they are computed once for all eight edge choices.
    let d_aaa = det(a[0], a[1], a[2]);
    let [d_baa, d_aba, d_aab] = [
        det(b[0], a[1], a[2]),
        det(a[0], b[1], a[2]),
        det(a[0], a[1], b[2]),
    ];
    let [d_abb, d_bab, d_bba] = [
        det(a[0], b[1], b[2]),
        det(b[0], a[1], b[2]),
        det(b[0], b[1], a[2]),
    ];
    let d_bbb = det(b[0], b[1], b[2]);
    for edges in 0..8usize {
        let e = [edges & 1, (edges >> 1) & 1, (edges >> 2) & 1];
        let [s0, s1, s2] = e.map(|e| if e == 0 { 1.0 } else { -1.0 });
        let cubic = [
            d_aaa,
            s0 * d_baa + s1 * d_aba + s2 * d_aab,
            s1 * s2 * d_abb + s0 * s2 * d_bab + s0 * s1 * d_bba,
            s0 * s1 * s2 * d_bbb,
        ];
        let (roots, count) = cubic_roots_in(cubic, max_mu);
        for &root in &roots[..count] {
            consider(root, [e[0], 2 + e[1], 4 + e[2]]);
        }
    }
    // Both edges of contact i and one of contact j: det(A_i, B_i, A_j +- mu B_j) = 0.
    for i in 0..3 {
        for j in (0..3).filter(|&j| j != i) {
            let (p, q) = (det(a[i], b[i], a[j]), det(a[i], b[i], b[j]));
            if q != 0.0 {
                let ratio = p / q;
                let edge = if ratio < 0.0 { 0 } else { 1 };
                consider(ratio.abs(), [2 * i, 2 * i + 1, 2 * j + edge]);
            }
        }
    }
    let roots = &mut roots[..n_roots];
    roots.sort_unstable_by(|x, y| y.0.total_cmp(&x.0));
    roots
        .iter()
        .find(|(root, triple)| supported(*root, *triple))
        .copied()
}

fn add(u: Wrench, v: Wrench) -> Wrench {
    Wrench::new(u.fx + v.fx, u.fy + v.fy, u.torque + v.torque)
}

/// The simple roots in (0, hi) of c0 + c1 x + c2 x^2 + c3 x^3 at which it changes sign: the
/// interval is cut at the derivative's roots into monotone pieces, and each piece with a sign change
/// is solved by Newton's method kept inside its bracket (bisection when a step leaves it).
fn cubic_roots_in(c: [f64; 4], hi: f64) -> ([f64; 3], usize) {
    let f = |x: f64| ((c[3] * x + c[2]) * x + c[1]) * x + c[0];
    let df = |x: f64| (3.0 * c[3] * x + 2.0 * c[2]) * x + c[1];
    let mut cuts = [0.0, hi, hi, hi];
    let mut n_cuts = 1;
    for x in quadratic_roots(3.0 * c[3], 2.0 * c[2], c[1])
        .into_iter()
        .flatten()
    {
        if x > 0.0 && x < hi {
            cuts[n_cuts] = x;
            n_cuts += 1;
        }
    }
    cuts[n_cuts] = hi;
    n_cuts += 1;
    cuts[..n_cuts].sort_by(f64::total_cmp);
    let mut roots = [0.0; 3];
    let mut count = 0;
    for piece in cuts[..n_cuts].windows(2) {
        let (mut lo, mut up) = (piece[0], piece[1]);
        let (f_lo, f_up) = (f(lo), f(up));
        let changes_sign = f_lo * f_up < 0.0;
        if !changes_sign || count == roots.len() {
            continue;
        }
        let rising = f_up > 0.0;
        let mut x = 0.5 * (lo + up);
        for _ in 0..100 {
            let fx = f(x);
            if fx == 0.0 {
                break;
            }
            if (fx > 0.0) == rising {
                up = x;
            } else {
                lo = x;
            }
            let d = df(x);
            let newton = x - fx / d;
            let next = if newton > lo && newton < up {
                newton
            } else {
                0.5 * (lo + up)
            };
            let done = (next - x).abs() <= 4.0 * f64::EPSILON * x.abs() || up - lo <= 4.0 * f64::EPSILON * up;
            x = next;
            if done {
                break;
            }
        }
        roots[count] = x;
        count += 1;
    }
    (roots, count)
}

/// The real roots of a x^2 + b x + c (the linear one when a = 0), by the cancellation-free formula.
fn quadratic_roots(a: f64, b: f64, c: f64) -> [Option<f64>; 2] {
    if a == 0.0 {
        return [(b != 0.0).then(|| -c / b), None];
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return [None, None];
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    if q == 0.0 {
        return [Some(0.0), None];
    }
    [Some(q / a), Some(c / q)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closure::test_shapes::{Rng, contacts_on_polygon, regular_polygon, torque_scale};
    use proptest::prelude::*;

    /// The threshold by regula falsi alone from [0, closed_mu]: the independent reference the
    /// closed form is checked against.
    fn by_regula_falsi(contacts: &[Contact], com: Point2, rho: f64, closed_mu: f64) -> f64 {
        let margin =
            |mu: f64| wrench_hull_test(contacts, mu, com, rho).map(|t| (t.force_closure, t.margin_l1));
        let m_open = margin(0.0).map_or(0.0, |m| m.1);
        let m_closed = margin(closed_mu).map_or(1.0, |m| m.1);
        regula_falsi(&margin, 0.0, m_open, closed_mu, m_closed).unwrap_or(f64::NAN)
    }

    /// Three contacts on a circle of radius `radius_px` about `com`, normals tilted off the centre.
    fn random_grasp(rng: &mut Rng, radius_px: f64, com: Point2) -> [Contact; 3] {
        std::array::from_fn(|_| {
            let a = rng.uniform(0.0, std::f64::consts::TAU);
            let tilt = rng.uniform(-0.7, 0.7);
            Contact {
                point: com + Vec2::new(a.cos(), a.sin()) * radius_px,
                inward_normal: Vec2::new(-(a + tilt).cos(), -(a + tilt).sin()),
            }
        })
    }

    /// Two answers of the same contract (upper ends of brackets around the hull test's switch point,
    /// each of width at most the tolerance) differ by at most that tolerance; twice it, for the
    /// hull test's rounding band.
    fn agree(a: f64, b: f64) -> bool {
        (a - b).abs() <= 2.0 * MIN_FRICTION_TOL.max(MIN_FRICTION_REL_TOL * a.max(b))
    }

    #[test]
    fn closed_form_threshold_matches_regula_falsi_on_random_three_finger_grasps() {
        let mut rng = Rng::new(11);
        let com = Point2::new(40.0, -7.0);
        let (mut closing, mut direct) = (0, 0);
        for _ in 0..3000 {
            let grasp = random_grasp(&mut rng, 80.0, com);
            let closed_mu = 1.5;
            let Ok(at) = wrench_hull_test(&grasp, closed_mu, com, 80.0) else {
                continue;
            };
            if !at.force_closure {
                continue;
            }
            closing += 1;
            let fast = min_friction_below(&grasp, com, 80.0, closed_mu, at.margin_l1);
            let slow = by_regula_falsi(&grasp, com, 80.0, closed_mu);
            let fast = fast.unwrap_or(f64::NAN);
            assert!(
                agree(fast, slow),
                "closed form {fast} vs regula falsi {slow}: {grasp:?}"
            );
            let candidate = three_contact_threshold(&grasp, com, 80.0, closed_mu);
            if candidate.is_some_and(|(c, _)| agree(c, slow)) {
                direct += 1;
            }
        }
        // The fast path must be the rule, not the exception: the candidate itself is within the
        // tolerance of the regula falsi answer for all but a few borderline grasps.
        assert!(closing > 1000, "{closing} closing grasps");
        assert!(
            direct * 100 >= closing * 99,
            "{direct} of {closing} found in closed form"
        );
    }

    #[test]
    fn contacts_at_a_tenth_along_every_triangle_side_need_friction_1_385641() {
        let tri = regular_polygon(3, 1.0, Vec2::new(0.0, 0.0));
        let grasp = contacts_on_polygon(&tri, &[(0, 0.1), (1, 0.1), (2, 0.1)]);
        let com = Vec2::new(0.0, 0.0);
        let mu = match min_friction(&grasp, com, torque_scale(&tri, com)) {
            Ok(Some(mu)) => mu,
            other => panic!("expected a threshold, got {other:?}"),
        };
        // 0.4 L / r = 0.8 sqrt(3) = 1.3856406...; tolerance 1e-6.
        assert!((mu - 0.8 * 3f64.sqrt()).abs() < 1e-6, "mu {mu}");
        assert!((mu - 1.385641).abs() < 1e-6);
    }

    #[test]
    fn edge_midpoints_of_a_triangle_close_with_any_friction() {
        // Normals concurrent at the centroid: mu* = 0, but mu = 0 itself is rank 2 (open).
        let tri = regular_polygon(3, 10.0, Vec2::new(50.0, 50.0));
        let grasp = contacts_on_polygon(&tri, &[(0, 0.5), (1, 0.5), (2, 0.5)]);
        let com = Vec2::new(50.0, 50.0);
        let mu = min_friction(&grasp, com, torque_scale(&tri, com));
        assert!(matches!(mu, Ok(Some(m)) if m > 0.0 && m < 1e-9), "{mu:?}");
    }

    #[test]
    fn normals_that_all_push_one_way_never_close() {
        // Parallel normals: every cone lies in the open half-plane y > 0, whatever mu, so no
        // combination of contact forces can pull the object down the screen.
        let c = |x: f64, y: f64| Contact {
            point: Vec2::new(x, y),
            inward_normal: Vec2::new(0.0, 1.0),
        };
        let grasp = [c(0.0, 0.0), c(1.0, 0.5), c(2.0, -0.3)];
        assert_eq!(min_friction(&grasp, Vec2::new(1.0, 1.0), 2.0), Ok(None));
    }

    #[test]
    fn four_contacts_that_close_without_friction_need_none() {
        let c = |x: f64, y: f64, nx: f64, ny: f64| Contact {
            point: Vec2::new(x, y),
            inward_normal: Vec2::new(nx, ny),
        };
        let grasp = [
            c(-1.0, -0.5, 1.0, 0.0),
            c(0.5, -1.0, 0.0, 1.0),
            c(1.0, -0.8, -1.0, 0.0),
            c(-0.5, 1.0, 0.0, -1.0),
        ];
        assert_eq!(min_friction(&grasp, Vec2::new(0.0, 0.0), 1.0), Ok(Some(0.0)));
    }

    #[test]
    fn cubic_roots_are_the_sign_changes_inside_the_interval() {
        // (x - 0.5)(x - 2)(x + 1) = x^3 - 1.5 x^2 - 1.5 x + 1: roots 0.5 and 2 in (0, 3); tolerance 1e-14.
        let (roots, count) = cubic_roots_in([1.0, -1.5, -1.5, 1.0], 3.0);
        assert_eq!(count, 2);
        assert!(
            (roots[0] - 0.5).abs() < 1e-14 && (roots[1] - 2.0).abs() < 1e-14,
            "{roots:?}"
        );
        // A linear "cubic" 3 - 2 x: root 1.5; none below it.
        let (roots, count) = cubic_roots_in([3.0, -2.0, 0.0, 0.0], 10.0);
        assert!(count == 1 && (roots[0] - 1.5).abs() < 1e-14, "{roots:?}");
        assert_eq!(cubic_roots_in([3.0, -2.0, 0.0, 0.0], 1.0).1, 0);
    }

    #[test]
    fn invalid_input_is_an_error_not_a_missing_threshold() {
        assert_eq!(
            min_friction(&[], Vec2::new(0.0, 0.0), 1.0),
            Err(ClosureError::NoContacts)
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 512, failure_persistence: None, ..ProptestConfig::default() })]

        #[test]
        fn three_finger_threshold_agrees_with_regula_falsi_and_closes(
            seed in any::<u64>(), radius_px in 1.0f64..500.0, closed_mu in 0.2f64..3.0,
        ) {
            let mut rng = Rng::new(seed);
            let com = Point2::new(rng.uniform(-50.0, 50.0), rng.uniform(-50.0, 50.0));
            let grasp = random_grasp(&mut rng, radius_px, com);
            let rho = radius_px * rng.uniform(0.5, 2.0);
            let at = wrench_hull_test(&grasp, closed_mu, com, rho);
            prop_assume!(at.as_ref().is_ok_and(|t| t.force_closure));
            let margin = at.map_or(0.0, |t| t.margin_l1);
            let fast = min_friction_below(&grasp, com, rho, closed_mu, margin).unwrap_or(f64::NAN);
            let slow = by_regula_falsi(&grasp, com, rho, closed_mu);
            prop_assert!(agree(fast, slow), "closed form {} vs regula falsi {}", fast, slow);
            prop_assert!(wrench_hull_test(&grasp, fast, com, rho).is_ok_and(|t| t.force_closure));
        }
    }
}
