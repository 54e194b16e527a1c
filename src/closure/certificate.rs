//! Force closure of three contacts as linear constraints on one point (docs/method.md section 4): the
//! focus p where the three lines of action meet, and a certificate (signs, orientation, p) that can
//! be re-checked exactly at other contact positions.
//!
//! **Why one point decides.** Three forces f_i at c_i in equilibrium have zero total moment, so
//! their lines of action meet in one point p (or are parallel). Each force then lies along
//! d_i = s_i (p - c_i) with s_i = +1 (p in front of the contact, inside the object's side) or
//! s_i = -1 (p behind it, as in three-point bending), and the forces balance with positive
//! magnitudes iff the d_i positively span the plane, i.e. cross(d_1, d_2), cross(d_2, d_3) and
//! cross(d_3, d_1) share a strict sign o. Since cross(d_i, d_j) = s_i s_j cross(c_j - c_i, p - c_i),
//! the grasp is force-closure iff for some s in {+1, -1}^3 and o in {+1, -1} a point p satisfies
//!
//! ```text
//! s_i cross(g-_i, p - c_i) > 0,  s_i cross(p - c_i, g+_i) > 0     (d_i strictly inside cone i)
//! o s_i s_j cross(c_j - c_i, p - c_i) > 0   for (i, j) = (1, 2), (2, 3), (3, 1)
//! ```
//!
//! nine strict inequalities, each linear in p. (Conversely such a p gives an equilibrium with every
//! cone-edge multiplier > 0, and with mu > 0 and distinct contacts the wrench matrix has rank 3, so
//! the origin is interior to the wrench hull. Parallel lines of action are limits of concurrent ones
//! because the cones are open.) mu = 0 makes each cone a ray, so no p exists.
//!
//! **Each of the 16 cases is a tiny LP.** Coordinates are centred and scaled, v = (p - m) / L with
//! m the contacts' centroid and L their largest distance from it, and every constraint row is
//! normalised so that its value is the signed distance from v to its line. Lines of action may be
//! nearly parallel, putting p very far away where plain distances grow without bound (the LP would
//! always run to the bound); so the slack is measured relative to the distance from the contacts,
//!
//! ```text
//! slack(v) = min_k dist_k(v) / (1 + |v|_inf)
//! ```
//!
//! a distance in units of L near the contacts and an angular margin (as seen from them) far away.
//! In homogeneous coordinates v = u / w this is the linear program: maximise t subject to
//! `a_k . u + b_k w >= t` (9 rows), `|u|_inf + w <= 1` (4 rows), `w >= 1 / (1 + FOCUS_RANGE)`
//! (at the optimum `|u|_inf + w = 1`, so t is the slack at v = u / w), solved by the small simplex
//! of `lp::small` (no external solver). Cases are pruned first by clipping the box
//! `|v|_inf <= FOCUS_RANGE` with the nine half-planes in a tree (three sign levels, then the
//! orientation), so that only cases with a non-empty region reach the LP; a closed random grasp
//! has about 2.5 such cases.
//!
//! **Two stages.** When parallel forces can balance, the slack of a far focus tends to their
//! angular margin, which is often the largest: the best focus then sits on the far bound (so for
//! about 40% of random closed grasps), a poor point to display or to reason about. So stage one
//! finds the best slack t* over all cases, and stage two, in the best case, returns the focus
//! nearest the contacts (|v|_inf smallest, i.e. w largest: the same LP with objective w) among
//! those with slack >= [`FOCUS_SLACK_SHARE`] t*. On random grasps 99% of the foci reported lie
//! within 10 L of the contacts' centroid.
//!
//! **Consequences of the bound, and limits.** The focus is searched only within
//! `|p - m|_inf <= FOCUS_RANGE * L` (10^6 L). A grasp whose lines of action can meet only farther
//! away, i.e. nearly parallel forces (three-point bending with mu below about 10^-6 relative to the
//! bar's proportions), gets no certificate although [`super::wrench_hull_test`] may call it closed
//! with a tiny epsilon. The certificate needs three distinct contacts: two fingers at one point
//! (closer than [`COINCIDENT_TOL`] L) make a two-point grasp, which only the hull test judges. The
//! hull test remains the ground truth; every certificate returned has passed the strict checks of
//! [`certificate_holds`] at the given contacts. Cross-checked against the hull test (tests in
//! `closure::cross_check`: 10^4 random and 10^4 deliberately degenerate grasps, with contacts at
//! corners and midpoints and mu = 1 against 45-degree sides; 2 x 10^6 of the latter in an offline
//! run): no disagreement outside the band |margin_l1| < 1e-9 of the boundary.

use super::{Contact, MAX_FRICTION};
use crate::cones::{cone_edges, unit_normal};
use crate::geometry::{Point2, Vec2};
use crate::lp::small::{MAX_ROWS, MAX_VARS, SmallLp, SmallLpOutcome};
use serde::Serialize;

/// The focus is searched within `|p - m|_inf <= FOCUS_RANGE * L` (m the contacts' centroid, L their
/// largest distance from it). 1e6.
pub const FOCUS_RANGE: f64 = 1e6;

/// A case counts as feasible when its normalised slack exceeds this. 1e-12. (The slack can be
/// second order in mu where epsilon is first order, e.g. an antipodal pair plus a finger near one of
/// them: a larger tolerance would reject such grasps at mu of order 1e-5.)
pub const SLACK_TOL: f64 = 1e-12;

/// The reported focus is the one nearest the contacts whose normalised slack is at least this share
/// of the best attainable. 0.5.
pub const FOCUS_SLACK_SHARE: f64 = 0.5;

/// Contacts closer than `COINCIDENT_TOL * L` to each other are coincident: no certificate. 1e-9.
pub const COINCIDENT_TOL: f64 = 1e-9;

/// A proof of force closure for three contacts: the focus p where the lines of action meet, which
/// side of each contact it lies on, and the orientation of the three force directions.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Certificate {
    /// The focus p, image frame, px.
    pub focus: Point2,
    /// s_i = +1 when p lies in front of contact i (the force pushes from c_i towards p), -1 when
    /// behind it (the force pushes from p's side through c_i).
    pub signs: [i8; 3],
    /// o = +1 when cross(d_1, d_2) > 0 (raw coordinates), -1 when < 0.
    pub orientation: i8,
    /// The normalised slack min_k dist_k / (L + |p - m|_inf) of the nine constraints at p: the
    /// smallest distance from p to the nine boundary lines relative to the contacts' scale L plus
    /// p's distance from their centroid m; dimensionless, > [`SLACK_TOL`], and at least
    /// [`FOCUS_SLACK_SHARE`] of the best attainable (module doc, two stages).
    pub slack: f64,
}

/// A certificate for three contacts from the case with the largest normalised slack over the 16
/// sign and orientation cases, with the focus nearest the contacts that keeps half of that slack
/// (module doc); `None` when the grasp is not force-closure (or only with a focus beyond
/// [`FOCUS_RANGE`]). Also `None` for mu <= 0 and for input it cannot judge (mu not finite or above
/// [`super::MAX_FRICTION`], non-finite points, normals with no direction, coincident contacts).
/// Ties between cases go to the first in the order s = (+,+,+), (+,+,-), ..., (-,-,-), o = +1, -1.
/// Allocation free (its cost per call is in BENCHMARKS.md, "Figures moved from code comments").
///
/// ```
/// use graspd::closure::{Contact, certificate_holds, find_certificate};
/// use graspd::geometry::Vec2;
/// let c = |x, y, nx, ny| Contact { point: Vec2::new(x, y), inward_normal: Vec2::new(nx, ny) };
/// let grasp = [c(-1.0, 0.0, 1.0, 0.0), c(1.0, 0.0, -1.0, 0.0), c(0.0, 1.0, 0.0, -1.0)];
/// let cert = find_certificate(&grasp, 0.5).ok_or("not certified")?;
/// assert!(certificate_holds(&cert, &grasp, 0.5));
/// assert!(find_certificate(&grasp, 0.0).is_none());
/// # Ok::<(), &str>(())
/// ```
pub fn find_certificate(contacts: &[Contact; 3], mu: f64) -> Option<Certificate> {
    let frame = Frame::new(contacts, mu)?;
    let mut best: Option<(Certificate, [Row; ROWS], [f64; MAX_VARS])> = None;
    let root = ConvexPolygon::box_of_half_side(FOCUS_RANGE);
    // One buffer per level of the case tree, so clipping copies nothing.
    let [mut p1, mut p2, mut p3, mut region, mut scratch] = [ConvexPolygon::EMPTY; 5];
    for s1 in SIGNS {
        if !root.clip_both_into(frame.cone_rows(0, s1), &mut scratch, &mut p1) {
            continue;
        }
        for s2 in SIGNS {
            if !p1.clip_both_into(frame.cone_rows(1, s2), &mut scratch, &mut p2) {
                continue;
            }
            for s3 in SIGNS {
                if !p2.clip_both_into(frame.cone_rows(2, s3), &mut scratch, &mut p3) {
                    continue;
                }
                let signs = [s1, s2, s3];
                for orientation in SIGNS {
                    let rows = frame.case_rows(signs, orientation);
                    let [o1, o2, o3] = [rows[6], rows[7], rows[8]];
                    if !(p3.clip_both_into([o1, o2], &mut scratch, &mut region)
                        && region.clip_into(&o3, &mut scratch))
                    {
                        continue;
                    }
                    let case_region = &scratch;
                    let Some((cert, x)) = frame.max_slack(&rows, case_region, signs, orientation) else {
                        continue;
                    };
                    if best.is_none_or(|(b, _, _)| cert.slack > b.slack)
                        && certificate_holds(&cert, contacts, mu)
                    {
                        best = Some((cert, rows, x));
                    }
                }
            }
        }
    }
    let (cert, rows, x) = best?;
    // Second stage: the focus nearest the contacts that keeps a fixed share of the best slack.
    match frame.nearest_focus(&rows, &x, &cert) {
        Some(near) if certificate_holds(&near, contacts, mu) => Some(near),
        _ => Some(cert),
    }
}

/// Checks the nine strict conditions of `cert` for `contacts` and `mu`, exactly as stated in the
/// module doc, in raw image coordinates. True means these contacts are force-closure (for mu > 0).
/// Used on the certificate's own contacts and on other contact positions, e.g. the corners of a box
/// of finger positions: the cone conditions are linear in c_i, the orientation ones bilinear in
/// (c_i, c_j), so checking corners decides a whole box.
pub fn certificate_holds(cert: &Certificate, contacts: &[Contact; 3], mu: f64) -> bool {
    let cones = contacts.map(|c| cone_edges(c.inward_normal, mu));
    certificate_holds_with_cones(cert, &contacts.map(|c| c.point), &cones, mu)
}

/// [`certificate_holds`] with each contact's cone edges `[g+, g-]` = `cone_edges(normal, mu)`
/// given, for callers that check one certificate at many positions of the same three normals
/// (the corners of a box of finger positions): the same arithmetic, so the same answer bit for bit.
pub fn certificate_holds_with_cones(
    cert: &Certificate,
    points: &[Point2; 3],
    cones: &[[Vec2; 2]; 3],
    mu: f64,
) -> bool {
    let valid_sign = |s: i8| s == 1 || s == -1;
    if !cert.signs.iter().all(|&s| valid_sign(s)) || !valid_sign(cert.orientation) {
        return false;
    }
    if !(mu.is_finite() && mu > 0.0 && mu <= MAX_FRICTION) {
        return false;
    }
    let p = cert.focus;
    for ((&point, &[g_plus, g_minus]), &s) in points.iter().zip(cones).zip(&cert.signs) {
        let d = (p - point) * f64::from(s);
        if !(g_minus.cross(d) > 0.0 && d.cross(g_plus) > 0.0) {
            return false;
        }
    }
    let o = f64::from(cert.orientation);
    for (i, j) in PAIRS {
        let (ci, cj) = (points[i], points[j]);
        let sign = o * f64::from(cert.signs[i]) * f64::from(cert.signs[j]);
        let positively_spanning = sign * (cj - ci).cross(p - ci) > 0.0;
        if !positively_spanning {
            return false;
        }
    }
    true
}

const SIGNS: [i8; 2] = [1, -1];
const PAIRS: [(usize, usize); 3] = [(0, 1), (1, 2), (2, 0)];
const ROWS: usize = 9;

/// A half-plane `a . v + b > 0` in the centred, scaled frame, |a| = 1 so the value is a distance.
#[derive(Clone, Copy, Debug, Default)]
struct Row {
    a: Vec2,
    b: f64,
}

impl Row {
    /// sign * cross(e, v - c) > 0 for a unit vector e.
    fn cross(e: Vec2, c: Vec2, sign: f64) -> Self {
        Self {
            a: Vec2::new(-e.y, e.x) * sign,
            b: -sign * e.cross(c),
        }
    }

    fn value(&self, v: Vec2) -> f64 {
        self.a.dot(v) + self.b
    }
}

/// The contacts in the centred, scaled frame v = (p - m) / L, with unit cone edges.
struct Frame {
    centre: Point2,
    scale: f64,
    points: [Vec2; 3],
    /// [unit g+, unit g-] per contact.
    edges: [[Vec2; 2]; 3],
    /// Unit vector from contact i to contact j for each of [`PAIRS`].
    pair_directions: [Vec2; 3],
}

impl Frame {
    fn new(contacts: &[Contact; 3], mu: f64) -> Option<Self> {
        if !(mu.is_finite() && mu > 0.0 && mu <= MAX_FRICTION) {
            return None;
        }
        if !contacts.iter().all(|c| c.point.is_finite()) {
            return None;
        }
        let centre = (contacts[0].point + contacts[1].point + contacts[2].point) / 3.0;
        let scale = contacts
            .iter()
            .fold(0.0f64, |m, c| m.max(c.point.distance(centre)));
        if !(scale > 0.0 && scale.is_finite()) {
            return None;
        }
        let mut points = [Vec2::default(); 3];
        let mut edges = [[Vec2::default(); 2]; 3];
        let edge_length = (1.0 + mu * mu).sqrt();
        for (i, c) in contacts.iter().enumerate() {
            let n = unit_normal(c.inward_normal)?;
            let [g_plus, g_minus] = cone_edges(n, mu);
            points[i] = (c.point - centre) / scale;
            edges[i] = [g_plus / edge_length, g_minus / edge_length];
        }
        let mut pair_directions = [Vec2::default(); 3];
        for (k, (i, j)) in PAIRS.into_iter().enumerate() {
            let along = points[j] - points[i];
            let length = along.norm();
            let distinct = length > COINCIDENT_TOL;
            if !distinct {
                return None;
            }
            pair_directions[k] = along / length;
        }
        Some(Self {
            centre,
            scale,
            points,
            edges,
            pair_directions,
        })
    }

    /// Contact i's two cone rows for sign s: s cross(g-, v - c) > 0 and s cross(v - c, g+) > 0.
    fn cone_rows(&self, i: usize, s: i8) -> [Row; 2] {
        let s = f64::from(s);
        let [g_plus, g_minus] = self.edges[i];
        [
            Row::cross(g_minus, self.points[i], s),
            Row::cross(g_plus, self.points[i], -s),
        ]
    }

    /// The nine rows of a case: cone rows of contacts 1, 2, 3, then the three orientation rows.
    fn case_rows(&self, signs: [i8; 3], orientation: i8) -> [Row; ROWS] {
        let mut rows = [Row::default(); ROWS];
        for i in 0..3 {
            let [left, right] = self.cone_rows(i, signs[i]);
            rows[2 * i] = left;
            rows[2 * i + 1] = right;
        }
        for (k, (i, j)) in PAIRS.into_iter().enumerate() {
            let sign = f64::from(orientation) * f64::from(signs[i]) * f64::from(signs[j]);
            rows[6 + k] = Row::cross(self.pair_directions[k], self.points[i], sign);
        }
        rows
    }

    /// Stage one: maximises the normalised slack of one case over its (non-empty) region. Returns
    /// the certificate and the LP solution (u_x, u_y, w, t).
    fn max_slack(
        &self,
        rows: &[Row; ROWS],
        region: &ConvexPolygon,
        signs: [i8; 3],
        orientation: i8,
    ) -> Option<(Certificate, [f64; MAX_VARS])> {
        // Variables x = (u_x, u_y, w, t) with v = u / w; rows in the form A x <= b.
        let mut lp = homogeneous_lp(4);
        for (k, r) in rows.iter().enumerate() {
            lp.rows[k] = [-r.a.x, -r.a.y, -r.b, 1.0];
        }
        lp.objective = [0.0, 0.0, 0.0, 1.0];
        let v0 = region.vertex_mean();
        let w0 = 1.0 / (1.0 + v0.x.abs().max(v0.y.abs()));
        let u0 = v0 * w0;
        let t0 = rows
            .iter()
            .fold(f64::INFINITY, |m, r| m.min(r.a.dot(u0) + r.b * w0));
        let SmallLpOutcome::Optimal { x, .. } = lp.maximise_from(&[u0.x, u0.y, w0, t0]) else {
            return None;
        };
        let cert = self.certificate_at(rows, &x, signs, orientation)?;
        Some((cert, x))
    }

    /// Stage two: among foci whose normalised slack is at least [`FOCUS_SLACK_SHARE`] of the best,
    /// the one nearest the contacts' centroid (|v|_inf smallest, i.e. w largest).
    fn nearest_focus(
        &self,
        rows: &[Row; ROWS],
        best: &[f64; MAX_VARS],
        cert: &Certificate,
    ) -> Option<Certificate> {
        let target = FOCUS_SLACK_SHARE * best[3];
        let mut lp = homogeneous_lp(3);
        for (k, r) in rows.iter().enumerate() {
            lp.rows[k] = [-r.a.x, -r.a.y, -r.b, 0.0];
            lp.rhs[k] = -target;
        }
        lp.objective = [0.0, 0.0, 1.0, 0.0];
        let SmallLpOutcome::Optimal { x, .. } = lp.maximise_from(best) else {
            return None;
        };
        self.certificate_at(rows, &x, cert.signs, cert.orientation)
    }

    fn certificate_at(
        &self,
        rows: &[Row; ROWS],
        x: &[f64; MAX_VARS],
        signs: [i8; 3],
        orientation: i8,
    ) -> Option<Certificate> {
        let w = x[2];
        let finite_focus = w >= 0.5 / (1.0 + FOCUS_RANGE);
        if !finite_focus {
            return None;
        }
        let v = Vec2::new(x[0], x[1]) / w;
        let slack = normalised_slack(rows, v);
        let feasible = slack > SLACK_TOL;
        if !feasible {
            return None;
        }
        Some(Certificate {
            focus: self.centre + v * self.scale,
            signs,
            orientation,
            slack,
        })
    }
}

/// The rows both stages share, after the nine case rows: `|u|_inf + w <= 1` and
/// `w >= 1 / (1 + FOCUS_RANGE)`, over `var_count` variables (u_x, u_y, w, and t when there are four).
fn homogeneous_lp(var_count: usize) -> SmallLp {
    let mut lp = SmallLp {
        row_count: ROWS + 5,
        var_count,
        rows: [[0.0; MAX_VARS]; MAX_ROWS],
        rhs: [0.0; MAX_ROWS],
        objective: [0.0; MAX_VARS],
    };
    let box_rows = [
        [1.0, 0.0, 1.0, 0.0],
        [-1.0, 0.0, 1.0, 0.0],
        [0.0, 1.0, 1.0, 0.0],
        [0.0, -1.0, 1.0, 0.0],
    ];
    for (k, r) in box_rows.into_iter().enumerate() {
        lp.rows[ROWS + k] = r;
        lp.rhs[ROWS + k] = 1.0;
    }
    lp.rows[ROWS + 4] = [0.0, 0.0, -1.0, 0.0];
    lp.rhs[ROWS + 4] = -1.0 / (1.0 + FOCUS_RANGE);
    lp
}

fn normalised_slack(rows: &[Row], v: Vec2) -> f64 {
    let min_distance = rows.iter().fold(f64::INFINITY, |m, r| m.min(r.value(v)));
    min_distance / (1.0 + v.x.abs().max(v.y.abs()))
}

/// A convex polygon with at most [`MAX_VERTICES`] vertices, on the stack. A box clipped by nine
/// half-planes has at most 13 in exact arithmetic; the spare room absorbs the extra vertices that
/// rounding can create at near-degenerate clips (running out would wrongly prune a case).
#[derive(Clone, Copy, Debug)]
struct ConvexPolygon {
    vertices: [Vec2; MAX_VERTICES],
    len: usize,
}

const MAX_VERTICES: usize = 32;

impl ConvexPolygon {
    fn box_of_half_side(h: f64) -> Self {
        let mut vertices = [Vec2::default(); MAX_VERTICES];
        vertices[..4].copy_from_slice(&[
            Vec2::new(-h, -h),
            Vec2::new(h, -h),
            Vec2::new(h, h),
            Vec2::new(-h, h),
        ]);
        Self { vertices, len: 4 }
    }

    const EMPTY: Self = Self {
        vertices: [Vec2 { x: 0.0, y: 0.0 }; MAX_VERTICES],
        len: 0,
    };

    /// Writes the part where `row` >= 0 into `out` (Sutherland-Hodgman for one half-plane); false
    /// when fewer than three vertices remain or the polygon is out of room.
    fn clip_into(&self, row: &Row, out: &mut Self) -> bool {
        out.len = 0;
        let n = self.len;
        for k in 0..n {
            let p = self.vertices[k];
            let q = self.vertices[(k + 1) % n];
            let (vp, vq) = (row.value(p), row.value(q));
            if vp >= 0.0 && out.push(p).is_none() {
                return false;
            }
            if (vp >= 0.0) != (vq >= 0.0) {
                let s = vp / (vp - vq);
                if out.push(p + (q - p) * s).is_none() {
                    return false;
                }
            }
        }
        out.len >= 3
    }

    /// Clips by two half-planes into `out`, using `scratch` in between.
    fn clip_both_into(&self, rows: [Row; 2], scratch: &mut Self, out: &mut Self) -> bool {
        self.clip_into(&rows[0], scratch) && scratch.clip_into(&rows[1], out)
    }

    fn push(&mut self, v: Vec2) -> Option<()> {
        let slot = self.vertices.get_mut(self.len)?;
        *slot = v;
        self.len += 1;
        Some(())
    }

    /// The mean of the vertices: inside the polygon (a convex combination of its vertices).
    fn vertex_mean(&self) -> Vec2 {
        let sum = self.vertices[..self.len]
            .iter()
            .fold(Vec2::default(), |s, &v| s + v);
        sum / self.len.max(1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closure::test_shapes::contact;
    use crate::closure::test_shapes::{contacts_on_polygon, regular_polygon};
    use crate::closure::wrench_hull_test;
    use proptest::prelude::*;

    fn triple(v: Vec<Contact>) -> [Contact; 3] {
        match v.as_slice() {
            [a, b, c] => [*a, *b, *c],
            _ => panic!("expected three contacts"),
        }
    }

    #[test]
    fn equilateral_edge_midpoints_are_certified_by_a_focus_near_the_centre() {
        let tri = regular_polygon(3, 1.0, Vec2::new(0.0, 0.0));
        let grasp = triple(contacts_on_polygon(&tri, &[(0, 0.5), (1, 0.5), (2, 0.5)]));
        assert!(find_certificate(&grasp, 0.0).is_none());
        let Some(cert) = find_certificate(&grasp, 0.5) else {
            panic!("not certified")
        };
        assert_eq!(cert.signs, [1, 1, 1]);
        // By symmetry the best focus is the centre (tolerance 1e-9).
        assert!(cert.focus.norm() < 1e-9, "focus {:?}", cert.focus);
        assert!(certificate_holds(&cert, &grasp, 0.5));
        // The focus' distance to each cone edge line is r sin(atan mu) (r the inradius; L = r here,
        // and the orientation lines are farther), so the slack is sin(atan 0.5) (tolerance 1e-9).
        assert!(
            (cert.slack - 0.5f64.atan().sin()).abs() < 1e-9,
            "slack {}",
            cert.slack
        );
    }

    #[test]
    fn the_centre_of_a_unit_triangle_certifies_the_middle_0_288675_of_every_side() {
        // With the focus fixed at the centre, contact i may slide anywhere within 2 mu r = 0.288675
        // centred on its side's midpoint: the corners of that box of positions pass, and just
        // beyond fails (tolerance 1e-3 of the half-width).
        let tri = regular_polygon(3, 1.0, Vec2::new(0.0, 0.0));
        let mu = 0.5;
        let half_width = mu / (2.0 * 3f64.sqrt());
        assert!((2.0 * half_width - 0.288675).abs() < 1e-6);
        let grasp = triple(contacts_on_polygon(&tri, &[(0, 0.5), (1, 0.5), (2, 0.5)]));
        let centred = |orientation| Certificate {
            focus: Vec2::new(0.0, 0.0),
            signs: [1, 1, 1],
            orientation,
            slack: 0.0,
        };
        let holding: Vec<Certificate> = [1, -1]
            .into_iter()
            .map(centred)
            .filter(|c| certificate_holds(c, &grasp, mu))
            .collect();
        assert_eq!(holding.len(), 1, "exactly one orientation fits");
        let cert = holding[0];
        for corner in 0..8 {
            let inside = |half: f64| {
                let at: Vec<(usize, f64)> = (0..3)
                    .map(|i| (i, 0.5 + if corner >> i & 1 == 1 { half } else { -half }))
                    .collect();
                triple(contacts_on_polygon(&tri, &at))
            };
            assert!(
                certificate_holds(&cert, &inside(half_width * 0.999), mu),
                "corner {corner}"
            );
            assert!(
                !certificate_holds(&cert, &inside(half_width * 1.001), mu),
                "corner {corner}"
            );
        }
    }

    #[test]
    fn square_grasps_with_known_epsilon_are_certified() {
        let sides = [
            contact(-1.0, 0.0, 1.0, 0.0),
            contact(1.0, 0.0, -1.0, 0.0),
            contact(0.0, 1.0, 0.0, -1.0),
        ];
        assert!(find_certificate(&sides, 0.5).is_some());
        let top_bottom = [
            contact(-0.5, 1.0, 0.0, -1.0),
            contact(0.5, 1.0, 0.0, -1.0),
            contact(0.0, -1.0, 0.0, 1.0),
        ];
        assert!(find_certificate(&top_bottom, 0.3).is_some());
    }

    #[test]
    fn contacts_at_a_tenth_along_every_side_are_certified_only_above_1_385641() {
        let tri = regular_polygon(3, 1.0, Vec2::new(0.0, 0.0));
        let grasp = triple(contacts_on_polygon(&tri, &[(0, 0.1), (1, 0.1), (2, 0.1)]));
        let critical = 0.8 * 3f64.sqrt();
        assert!(find_certificate(&grasp, critical + 1e-6).is_some());
        assert!(find_certificate(&grasp, critical - 1e-6).is_none());
    }

    #[test]
    fn three_point_bending_is_certified_by_a_focus_behind_a_contact() {
        // Bar [0, 10] x [0, 1]: fingers press down at x = 1 and 9 on the top, up at x = 5 underneath.
        let grasp = [
            contact(1.0, 0.0, 0.0, 1.0),
            contact(9.0, 0.0, 0.0, 1.0),
            contact(5.0, 1.0, 0.0, -1.0),
        ];
        for mu in [0.05, 0.01, 0.3] {
            let Some(cert) = find_certificate(&grasp, mu) else {
                panic!("mu {mu}: no certificate")
            };
            assert!(cert.signs.contains(&-1), "mu {mu}: {cert:?}");
            assert!(certificate_holds(&cert, &grasp, mu));
            // The lines of action are nearly vertical: the focus is far above or below the bar.
            assert!((cert.focus.y - 0.5).abs() > 1.0 / mu, "mu {mu}: {cert:?}");
            let closed =
                wrench_hull_test(&grasp, mu, Vec2::new(5.0, 0.5), 26f64.sqrt()).map(|t| t.force_closure);
            assert_eq!(closed, Ok(true));
        }
    }

    #[test]
    fn bottom_left_and_chamfer_contacts_get_no_certificate() {
        let shape = crate::closure::test_shapes::chamfered_square();
        let grasp = triple(contacts_on_polygon(
            &shape,
            &[(0, 3.0 / 7.0), (1, 0.5), (2, 3.0 / 7.0)],
        ));
        for mu in [0.1, 0.5, 0.9] {
            assert!(find_certificate(&grasp, mu).is_none(), "mu {mu}");
        }
    }

    #[test]
    fn invalid_input_gets_no_certificate_and_malformed_certificates_never_hold() {
        let good = [
            contact(-1.0, 0.0, 1.0, 0.0),
            contact(1.0, 0.0, -1.0, 0.0),
            contact(0.0, 1.0, 0.0, -1.0),
        ];
        assert!(find_certificate(&good, f64::NAN).is_none());
        assert!(find_certificate(&good, -0.5).is_none());
        let mut bad = good;
        bad[1].inward_normal = Vec2::new(0.0, 0.0);
        assert!(find_certificate(&bad, 0.5).is_none());
        let mut coincident = good;
        coincident[1].point = coincident[0].point;
        assert!(find_certificate(&coincident, 0.5).is_none());
        let Some(cert) = find_certificate(&good, 0.5) else {
            panic!("not certified")
        };
        assert!(!certificate_holds(
            &Certificate {
                signs: [1, 0, 1],
                ..cert
            },
            &good,
            0.5
        ));
        assert!(!certificate_holds(
            &Certificate {
                orientation: 2,
                ..cert
            },
            &good,
            0.5
        ));
        assert!(!certificate_holds(&cert, &good, 0.0));
        assert!(!certificate_holds(
            &Certificate {
                focus: Vec2::new(f64::NAN, 0.0),
                ..cert
            },
            &good,
            0.5
        ));
    }

    proptest! {
        #[test]
        fn a_certificate_holds_for_its_own_contacts_and_only_for_closed_grasps(
            seed in any::<u64>(), mu in 0.0f64..1.5,
        ) {
            let mut rng = crate::closure::test_shapes::Rng::new(seed);
            let poly = crate::closure::test_shapes::random_polygon(&mut rng);
            let at: Vec<(usize, f64)> = (0..3).map(|_| (rng.below(poly.len()), rng.uniform(0.0, 1.0))).collect();
            let grasp = triple(contacts_on_polygon(&poly, &at));
            if let Some(cert) = find_certificate(&grasp, mu) {
                prop_assert!(certificate_holds(&cert, &grasp, mu));
                prop_assert!(cert.slack > SLACK_TOL && cert.slack <= 1.0);
                let com = crate::closure::test_shapes::centroid(&poly);
                let rho = crate::closure::test_shapes::torque_scale(&poly, com);
                let hull = wrench_hull_test(&grasp, mu, com, rho);
                prop_assert!(matches!(hull, Ok(t) if t.force_closure || t.margin_l1 > -1e-9), "{hull:?}");
            }
        }
    }
}
