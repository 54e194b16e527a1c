//! Test fixtures for the closure tests: polygons in the image frame (y down, ccw as displayed),
//! contacts on their sides with inward normals, and a small deterministic random generator.

use super::Contact;
use crate::geometry::{Point2, Vec2, signed_area_displayed};

/// SplitMix64: deterministic, seedable, good enough for test inputs.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }

    /// Uniform in 0..n (n >= 1).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }

    /// Standard normal (Box-Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform(f64::MIN_POSITIVE, 1.0);
        let u2 = self.uniform(0.0, 1.0);
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// The square [0, 10]^2 with its bottom-left corner cut at 45 degrees, ccw as displayed (y down):
/// contacts on the left side, the chamfer and the bottom all push up and to the right.
pub fn chamfered_square() -> [Point2; 5] {
    [
        Vec2::new(0.0, 0.0),
        Vec2::new(0.0, 7.0),
        Vec2::new(3.0, 10.0),
        Vec2::new(10.0, 10.0),
        Vec2::new(10.0, 0.0),
    ]
}

/// Regular polygon with `n` sides of length `side` about `centre`, ccw as displayed, one vertex
/// straight up the screen.
pub fn regular_polygon(n: usize, side: f64, centre: Point2) -> Vec<Point2> {
    let circumradius = side / (2.0 * (std::f64::consts::PI / n as f64).sin());
    // Raw angles decreasing: counter-clockwise as displayed with y down. Angle -pi/2 is screen-up.
    (0..n)
        .map(|k| {
            let a = -std::f64::consts::FRAC_PI_2 - std::f64::consts::TAU * k as f64 / n as f64;
            centre + Vec2::new(a.cos(), a.sin()) * circumradius
        })
        .collect()
}

/// A random polygon, ccw as displayed, somewhere in a 1000 x 1000 px image: half the time a
/// star-shaped polygon with 3 to 9 vertices (often non-convex), otherwise shapes with exactly
/// parallel sides (axis-aligned or rotated rectangles, regular polygons), where grasps with
/// antiparallel normals and exact degeneracies are common.
pub fn random_polygon(rng: &mut Rng) -> Vec<Point2> {
    let centre = Vec2::new(rng.uniform(200.0, 800.0), rng.uniform(200.0, 800.0));
    let size = rng.uniform(20.0, 200.0);
    let kind = rng.below(6);
    let poly: Vec<Point2> = match kind {
        0..=2 => {
            let n = 3 + rng.below(7);
            let mut angles: Vec<f64> = (0..n).map(|_| rng.uniform(0.0, std::f64::consts::TAU)).collect();
            angles.sort_by(|a, b| b.total_cmp(a));
            angles
                .iter()
                .map(|&a| centre + Vec2::new(a.cos(), a.sin()) * (size * rng.uniform(0.3, 1.0)))
                .collect()
        }
        3 | 4 => {
            // Whole-pixel rectangle corners, as the contour stage produces; rotated half the time.
            let (w, h) = ((size * rng.uniform(0.2, 1.0)).round().max(1.0), size.round());
            let angle = if kind == 4 {
                rng.uniform(0.0, std::f64::consts::TAU)
            } else {
                0.0
            };
            let corners = [
                Vec2::new(0.0, 0.0),
                Vec2::new(0.0, h),
                Vec2::new(w, h),
                Vec2::new(w, 0.0),
            ];
            corners
                .iter()
                .map(|&c| centre.map_round() + rotate(c, angle))
                .collect()
        }
        _ => {
            let angle = rng.uniform(0.0, std::f64::consts::TAU);
            let n = 3 + rng.below(6);
            regular_polygon(n, size, Vec2::new(0.0, 0.0))
                .iter()
                .map(|&v| centre + rotate(v, angle))
                .collect()
        }
    };
    if signed_area_displayed(&poly) > 1.0 {
        poly
    } else {
        regular_polygon(3, size, centre)
    }
}

trait MapRound {
    fn map_round(self) -> Self;
}

impl MapRound for Vec2 {
    fn map_round(self) -> Self {
        Vec2::new(self.x.round(), self.y.round())
    }
}

/// Contacts at fraction `s` along side `edge` (from vertex `edge` to `edge + 1`) with the inward
/// normal of a ccw-as-displayed polygon.
pub fn contacts_on_polygon(poly: &[Point2], at: &[(usize, f64)]) -> Vec<Contact> {
    assert!(
        signed_area_displayed(poly) > 0.0,
        "fixture polygon must be ccw as displayed"
    );
    at.iter()
        .map(|&(edge, s)| {
            let a = poly[edge % poly.len()];
            let b = poly[(edge + 1) % poly.len()];
            let tangent = (b - a) / (b - a).norm();
            Contact {
                point: a + (b - a) * s,
                inward_normal: tangent.inward_normal_of_ccw_tangent(),
            }
        })
        .collect()
}

/// A contact at (x, y) with inward normal (nx, ny).
pub fn contact(x: f64, y: f64, nx: f64, ny: f64) -> Contact {
    Contact {
        point: Vec2::new(x, y),
        inward_normal: Vec2::new(nx, ny),
    }
}

/// Area centroid of a simple polygon.
pub fn centroid(poly: &[Point2]) -> Point2 {
    let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for (i, &p) in poly.iter().enumerate() {
        let q = poly[(i + 1) % poly.len()];
        let w = p.cross(q);
        a += w;
        cx += (p.x + q.x) * w;
        cy += (p.y + q.y) * w;
    }
    Vec2::new(cx / (3.0 * a), cy / (3.0 * a))
}

/// rho: the largest distance from the com to a vertex.
pub fn torque_scale(poly: &[Point2], com: Point2) -> f64 {
    poly.iter().fold(0.0, |m, p| m.max(p.distance(com)))
}

/// Rotation by `angle` radians in raw coordinates.
pub fn rotate(v: Vec2, angle: f64) -> Vec2 {
    let (s, c) = angle.sin_cos();
    Vec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}
