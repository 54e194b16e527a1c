//! Force-closure analysis of contacts given directly (the library function behind `/v1/analyze`).
//!
//! Two or more contacts (points with inward normals), mu, the centre of mass and the torque scale
//! rho: the exact wrench-hull test decides and gives epsilon (any number of contacts, up to
//! [`crate::closure::MAX_CONTACTS`]); with exactly three, the focus certificate says where the lines
//! of action meet, with two the focus is the contact line's midpoint (both lines of action lie on
//! it, as in a two-finger plan) and `min_friction` has its closed form
//! ([`crate::closure::pair_min_friction`]). A grasp that does not close says why, with the same
//! reasons as rejected triplets and pairs (`not_antipodal` for two contacts whose normals cannot
//! face each other within the cones).

use crate::closure::min_friction::MIN_FRICTION_SEARCH_MAX;
use crate::closure::{
    ClosureError, Contact, find_certificate, min_friction, pair_min_friction, wrench_hull_test,
};
use crate::geometry::Point2;
use crate::search::pair::normals_can_be_antipodal;
use crate::search::{Rejection, cones_can_balance};
use serde::Serialize;

/// The verdict on a set of contacts.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Analysis {
    pub force_closure: bool,
    /// Ferrari-Canny epsilon (L1) with torque scale rho; 0 when not force-closure.
    pub epsilon_l1: f64,
    /// For three contacts that close: where their lines of action meet (the certificate); for two
    /// that close, the midpoint of the line joining them.
    pub focus: Option<Point2>,
    /// The smallest mu at which these contacts close; `null` if they would not close at mu = 1000.
    pub min_friction: Option<f64>,
    /// Why the contacts do not close; `null` when they do.
    pub reason: Option<Rejection>,
}

/// The largest friction coefficient analysed: `min_friction`'s search limit, 1000.
pub const MAX_ANALYZE_FRICTION: f64 = MIN_FRICTION_SEARCH_MAX;

/// Analyse `contacts` (at least two) at friction `mu`, 0 <= mu <= [`MAX_ANALYZE_FRICTION`].
///
/// The bound is `min_friction`'s search limit: a grasp analysed above it could close while its
/// `min_friction` said it never does.
pub fn analyze(contacts: &[Contact], mu: f64, com: Point2, rho: f64) -> Result<Analysis, ClosureError> {
    if !(mu.is_finite() && (0.0..=MAX_ANALYZE_FRICTION).contains(&mu)) {
        return Err(ClosureError::InvalidFriction {
            mu,
            max: MAX_ANALYZE_FRICTION,
        });
    }
    let test = wrench_hull_test(contacts, mu, com, rho)?;
    let focus = match contacts {
        [a, b] if test.force_closure => Some((a.point + b.point) * 0.5),
        [a, b, c] if test.force_closure => find_certificate(&[*a, *b, *c], mu).map(|c| c.focus),
        _ => None,
    };
    let reason = (!test.force_closure).then(|| {
        let normals: Vec<_> = contacts.iter().map(|c| c.inward_normal).collect();
        if test.rank < 3 {
            Rejection::Degenerate
        } else if let [a, b] = normals[..]
            && !normals_can_be_antipodal(a, b, mu)
        {
            Rejection::NotAntipodal
        } else if !cones_can_balance(&normals, mu) {
            Rejection::NormalsCannotBalance
        } else {
            Rejection::NoForceClosure
        }
    });
    Ok(Analysis {
        force_closure: test.force_closure,
        epsilon_l1: test.epsilon_l1,
        focus,
        min_friction: match contacts {
            [a, b] => pair_min_friction(a, b).filter(|&m| m <= MIN_FRICTION_SEARCH_MAX),
            _ => min_friction(contacts, com, rho)?,
        },
        reason,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Vec2;

    fn c(x: f64, y: f64, nx: f64, ny: f64) -> Contact {
        Contact {
            point: Vec2::new(x, y),
            inward_normal: Vec2::new(nx, ny),
        }
    }

    #[test]
    fn the_square_left_right_bottom_grasp_closes_with_epsilon_one_third_and_a_focus() {
        // docs/method.md section 5: square of side 2, mu = 0.5, rho = 1 (tolerance 1e-6).
        let grasp = [
            c(-1.0, 0.0, 1.0, 0.0),
            c(1.0, 0.0, -1.0, 0.0),
            c(0.0, 1.0, 0.0, -1.0),
        ];
        let a = analyze(&grasp, 0.5, Point2::new(0.0, 0.0), 1.0).unwrap();
        assert!(a.force_closure && (a.epsilon_l1 - 1.0 / 3.0).abs() < 1e-6);
        assert!(a.focus.is_some() && a.reason.is_none());
        // Parallel opposite fingers hold at any friction above zero (up to the bisection's 1e-9).
        assert!(a.min_friction.unwrap() < 1e-6, "{:?}", a.min_friction);
    }

    #[test]
    fn contacts_pushing_one_way_cannot_balance_and_frictionless_ones_do_not_close() {
        let one_way = [
            c(0.0, 0.0, 1.0, 0.0),
            c(1.0, 1.0, 0.0, -1.0),
            c(0.5, 0.5, 0.7, -0.7),
        ];
        let a = analyze(&one_way, 0.3, Point2::new(0.5, 0.0), 1.0).unwrap();
        assert_eq!(a.reason, Some(Rejection::NormalsCannotBalance));
        let triangle = [
            c(0.0, 0.5, 1.0, 0.0),
            c(1.0, 0.0, -0.6, 0.8),
            c(1.0, 1.0, -0.6, -0.8),
        ];
        let b = analyze(&triangle, 0.0, Point2::new(0.6, 0.5), 1.0).unwrap();
        assert!(!b.force_closure && b.reason.is_some() && b.epsilon_l1 == 0.0);
    }

    #[test]
    fn two_facing_contacts_close_with_the_hull_s_epsilon_and_two_crossed_ones_are_not_antipodal() {
        // A 4 x 2 rectangle pinched on its long sides at the middle, com at its centre, rho half
        // its diagonal: closes for any mu > 0, focus at the midpoint, min_friction 0 (the contact
        // line along both normals); epsilon is the hull test's (tolerance 1e-12).
        let (top, bottom) = (c(0.0, -1.0, 0.0, 1.0), c(0.0, 1.0, 0.0, -1.0));
        let rho = 5f64.sqrt();
        let a = analyze(&[top, bottom], 0.3, Point2::new(0.0, 0.0), rho).unwrap();
        let hull = wrench_hull_test(&[top, bottom], 0.3, Point2::new(0.0, 0.0), rho).unwrap();
        assert!(a.force_closure && a.reason.is_none());
        assert!((a.epsilon_l1 - hull.epsilon_l1).abs() < 1e-12 && a.epsilon_l1 > 0.0);
        assert_eq!(a.focus, Some(Point2::new(0.0, 0.0)));
        assert!(a.min_friction.unwrap() < 1e-12, "{:?}", a.min_friction);
        // One finger on the top, one on the right side: the normals are 90 degrees apart, beyond
        // 2 atan(0.5) = 53 degrees.
        let side = c(2.0, 0.0, -1.0, 0.0);
        let b = analyze(&[top, side], 0.5, Point2::new(0.0, 0.0), rho).unwrap();
        assert!(!b.force_closure && b.focus.is_none());
        assert_eq!(b.reason, Some(Rejection::NotAntipodal));
        // Facing but offset: the contact line leaves the cones at mu = 0.1 (tan = 1 / 2), closes
        // from mu = 1/2 on.
        let offset = c(1.0, 1.0, 0.0, -1.0);
        let d = analyze(&[top, offset], 0.1, Point2::new(0.0, 0.0), rho).unwrap();
        assert_eq!(d.reason, Some(Rejection::NoForceClosure));
        assert!((d.min_friction.unwrap() - 0.5).abs() < 1e-12);
        assert!(
            analyze(&[top, offset], 0.51, Point2::new(0.0, 0.0), rho)
                .unwrap()
                .force_closure
        );
    }

    #[test]
    fn four_contacts_are_judged_by_the_hull_test_alone() {
        let grasp = [
            c(-1.0, 0.0, 1.0, 0.0),
            c(1.0, 0.0, -1.0, 0.0),
            c(0.0, 1.0, 0.0, -1.0),
            c(0.0, -1.0, 0.0, 1.0),
        ];
        let a = analyze(&grasp, 0.2, Point2::new(0.0, 0.0), 1.0).unwrap();
        assert!(a.force_closure && a.focus.is_none());
    }

    #[test]
    fn invalid_input_is_an_error_not_a_verdict() {
        let grasp = [
            c(0.0, 0.0, 0.0, 0.0),
            c(1.0, 0.0, -1.0, 0.0),
            c(0.0, 1.0, 0.0, -1.0),
        ];
        assert!(analyze(&grasp, 0.5, Point2::new(0.0, 0.0), 1.0).is_err());
        assert!(analyze(&grasp[1..], 0.5, Point2::new(0.0, 0.0), -1.0).is_err());
    }
}
