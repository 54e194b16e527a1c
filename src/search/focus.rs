//! The certificates of step 3 from what the search already has: the focus where the lines of action
//! of forces in equilibrium meet (with its signs s and orientation o), the eight sign cases, and the
//! orientation a focus gives three contacts.

use super::PAIRS;
use crate::closure::{Certificate, Contact, certificate_holds};
use crate::geometry::{Point2, Vec2};

/// The certificate given by forces in equilibrium at `contacts` (each strictly inside its cone):
/// their lines of action meet at the focus p, s_i says whether p lies ahead of c_i along f_i, and
/// o is the sign of cross(d_1, d_2). None when the lines are too near parallel to intersect
/// accurately or the strict checks of `certificate_holds` fail in rounding.
pub(super) fn certificate_of_forces(
    contacts: &[Contact; 3],
    forces: &[Vec2; 3],
    mu: f64,
) -> Option<Certificate> {
    // Intersect the pair of lines that meet at the widest angle.
    let sine = |i: usize, j: usize| {
        let (fi, fj) = (forces[i], forces[j]);
        fi.cross(fj) / (fi.norm() * fj.norm())
    };
    let (i, j) = PAIRS
        .into_iter()
        .max_by(|a, b| sine(a.0, a.1).abs().total_cmp(&sine(b.0, b.1).abs()))?;
    if sine(i, j).is_nan() || sine(i, j).abs() <= 1e-6 {
        return None;
    }
    let (ci, cj) = (contacts[i].point, contacts[j].point);
    let u = (cj - ci).cross(forces[j]) / forces[i].cross(forces[j]);
    let focus = ci + forces[i] * u;
    if !focus.is_finite() {
        return None;
    }
    let signs: [i8; 3] = std::array::from_fn(|k| {
        if (focus - contacts[k].point).dot(forces[k]) >= 0.0 {
            1
        } else {
            -1
        }
    });
    let d = |k: usize| (focus - contacts[k].point) * f64::from(signs[k]);
    let cert = Certificate {
        focus,
        signs,
        orientation: if d(0).cross(d(1)) > 0.0 { 1 } else { -1 },
        slack: 0.0,
    };
    certificate_holds(&cert, contacts, mu).then_some(cert)
}

/// The eight sign vectors s in {+1, -1}^3, in a fixed order.
pub(super) fn all_signs() -> impl Iterator<Item = [i8; 3]> {
    (0..8u8).map(|k| std::array::from_fn(|i| if k >> (2 - i) & 1 == 0 { 1 } else { -1 }))
}

/// o such that o s_i s_j cross(c_j - c_i, p - c_i) > 0 for all three pairs, if one exists.
pub(super) fn orientation_at(focus: Point2, signs: [i8; 3], contacts: &[Contact; 3]) -> Option<i8> {
    let v: [f64; 3] = std::array::from_fn(|k| {
        let (i, j) = (k, (k + 1) % 3);
        let (ci, cj) = (contacts[i].point, contacts[j].point);
        (signs[i] * signs[j]) as f64 * (cj - ci).cross(focus - ci)
    });
    if v.iter().all(|&x| x > 0.0) {
        Some(1)
    } else if v.iter().all(|&x| x < 0.0) {
        Some(-1)
    } else {
        None
    }
}
