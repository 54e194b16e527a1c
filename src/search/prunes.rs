//! Step 1 of the search, the prunes (no LP): three cones that fit in one closed half-plane cannot
//! balance (`normals_cannot_balance`), and three regions on one line give no torque (`degenerate`).

use super::RegionLine;
use crate::geometry::Vec2;

/// Angular tolerance of the normals prune, radians: borderline cases go on to the LP.
const PRUNE_ANGLE_TOL: f64 = 1e-9;

/// Whether forces inside the open cones can sum to zero: false iff all the cones fit in
/// one closed half-plane {d : m.d >= 0}. For cone i (axis angle nu_i, half-angle alpha) that holds
/// iff angle(m) is within h = pi/2 - alpha of nu_i, so the test is whether the arcs of half-width
/// h have a common point; if they do, it is at one of their start points.
pub fn cones_can_balance(normals: &[Vec2], mu: f64) -> bool {
    let h = std::f64::consts::FRAC_PI_2 - mu.atan() - PRUNE_ANGLE_TOL;
    if h < 0.0 {
        return true;
    }
    let (sin_h, cos_h) = h.sin_cos();
    let unit = |n: &Vec2| n.normalized().unwrap_or_default();
    // Angular distance <= h between unit vectors is a dot product >= cos h (h < pi/2). The arc's
    // own start is within h of its centre by construction; rounding must not say otherwise.
    !normals.iter().enumerate().any(|(k, nk)| {
        let n = unit(nk);
        let m = Vec2::new(n.x * cos_h + n.y * sin_h, -n.x * sin_h + n.y * cos_h);
        normals
            .iter()
            .enumerate()
            .all(|(i, ni)| i == k || m.dot(unit(ni)) >= cos_h)
    })
}

/// Whether the three regions lie on one line (then no placement gives torque).
pub(super) fn collinear(regions: &[RegionLine; 3]) -> bool {
    let scale = regions.iter().map(|r| r.length_px).fold(1.0, f64::max);
    let t = regions[0].tangent;
    regions[1..].iter().all(|r| {
        r.tangent.cross(t).abs() < 1e-12 && (r.start - regions[0].start).cross(t).abs() < 1e-9 * scale
    })
}
