//! Force closure of planar grasps (docs/method.md section 4): the exact test at fixed contacts, its
//! quality, and a certificate that can be checked for whole boxes of contact positions.
//!
//! A grasp by N point contacts with friction (coefficient mu) is **force-closure** when the contact
//! forces, each inside its friction cone, can resist every external wrench. Three facts organise
//! this module:
//!
//! 1. [`hull`]: the ground truth. With the primitive wrenches w = (g.x, g.y, ((c - com) x g) / rho)
//!    of both cone edges g of every contact ([`wrench`]), the grasp is force-closure iff the origin
//!    lies strictly inside their convex hull, and the Ferrari-Canny epsilon (L1) is the distance
//!    from the origin to the nearest facet. Works for any N from 1 to [`MAX_CONTACTS`].
//! 2. [`certificate`]: for three contacts, the same decision as linear constraints on one point p,
//!    where the three lines of action meet (the paper's "focus"): for signs s_i (in front of or
//!    behind contact i) and an orientation o, s_i (p - c_i) strictly inside cone i and the three
//!    directions positively spanning the plane. Three forces in equilibrium have concurrent lines
//!    of action, which is why one point decides. A certificate found at some contacts can be
//!    re-checked exactly at others ([`certificate_holds`]), which is what makes independent contact
//!    regions computable.
//! 3. [`min_friction`](mod@min_friction): closure is monotone in mu (cones only grow), so the
//!    closing mu form an interval; its lower end is a root of a wrench determinant for three
//!    contacts (confirmed by the exact test on both sides), else found by regula falsi on the
//!    exact test.
//! 4. [`pair`](mod@pair): for two contacts the hull test has a closed form: they close iff the line
//!    joining them lies strictly inside both cones (pinching or spreading), with the minimum
//!    friction as the tan of an angle.
//!
//! Conventions: image frame (x right, y down), `Vec2::cross` in raw coordinates, inward normals.
//! Whether a grasp closes does not depend on com or rho (changing them maps the wrenches by an
//! invertible linear map); epsilon does, which is why rho is fixed as the com's largest distance to
//! a polygon vertex, making epsilon invariant under rigid motions and uniform scaling.
//! Three frictionless fingers never close a planar object (three wrenches span at most a triangle);
//! with friction, two fingers can.

pub mod wrench;
pub mod hull;
pub mod certificate;
pub mod min_friction;
pub mod pair;

#[cfg(test)]
pub(crate) mod test_shapes;
#[cfg(test)]
mod cross_check;

pub use certificate::{Certificate, certificate_holds, certificate_holds_with_cones, find_certificate};
pub use hull::{Contact, HullTest, hull_test_of_wrenches, wrench_hull_test};
pub use min_friction::{min_friction, min_friction_below};
pub use pair::{PairGrip, pair_closes, pair_epsilon_l1, pair_grip, pair_min_friction, pair_pinches};
pub use wrench::{Wrench, contact_wrenches, primitive_wrench};

use crate::geometry::Point2;
use thiserror::Error;

/// Largest number of contacts the hull test accepts. Brute-force facet enumeration scans C(2N, 3)
/// triples, 341,376 at N = 64, which keeps one test in milliseconds (figures in BENCHMARKS.md,
/// "Figures moved from code comments").
pub const MAX_CONTACTS: usize = 64;

/// Largest friction coefficient accepted (half-angle 89.99994 degrees); beyond it the wrench
/// coordinates lose the precision the tests need.
pub const MAX_FRICTION: f64 = 1e6;

/// Inputs the closure tests cannot work with. Outcomes such as "not force-closure" are data
/// ([`HullTest`]), never errors.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ClosureError {
    #[error("no contacts given: the force-closure test needs at least one")]
    NoContacts,

    #[error("{count} contacts given, over the maximum of {max}")]
    TooManyContacts { count: usize, max: usize },

    #[error("friction coefficient mu = {mu} is invalid: expected a finite number in [0, {max}]")]
    InvalidFriction { mu: f64, max: f64 },

    #[error("torque scale rho = {rho} is invalid: expected a finite length > 0 px")]
    InvalidTorqueScale { rho: f64 },

    #[error("centre of mass ({x}, {y}) is not finite")]
    NonFiniteCom { x: f64, y: f64 },

    #[error("contact {index} has a non-finite point")]
    NonFiniteContact { index: usize },

    #[error("contact {index} has inward normal ({nx}, {ny}), which has no direction (length <= 1e-12)")]
    DegenerateNormal { index: usize, nx: f64, ny: f64 },

    #[error("contact {index} gives a non-finite wrench: its distance from the com over rho overflows")]
    NonFiniteWrench { index: usize },
}

/// Checks what does not depend on the individual contacts.
pub(crate) fn validate_inputs(count: usize, mu: f64, com: Point2, rho: f64) -> Result<(), ClosureError> {
    if count == 0 {
        return Err(ClosureError::NoContacts);
    }
    if count > MAX_CONTACTS {
        return Err(ClosureError::TooManyContacts {
            count,
            max: MAX_CONTACTS,
        });
    }
    if !(mu.is_finite() && (0.0..=MAX_FRICTION).contains(&mu)) {
        return Err(ClosureError::InvalidFriction {
            mu,
            max: MAX_FRICTION,
        });
    }
    if !(rho.is_finite() && rho > 0.0) {
        return Err(ClosureError::InvalidTorqueScale { rho });
    }
    if !com.is_finite() {
        return Err(ClosureError::NonFiniteCom { x: com.x, y: com.y });
    }
    Ok(())
}
