//! Complete search for one pair of grasping regions and a parallel jaw: is there a placement of two
//! fingers along the two regions that closes by pinching, reachable by jaws closing from outside,
//! and which intervals of positions are certified (docs/method.md section 4, "Two fingers").
//!
//! Each region is a straight piece c_i(beta_i) = u_i0 + beta_i t_i, 0 <= beta_i <= l_i, with one
//! inward normal, so its friction cone is the same all along it. Two contacts close by a pinch iff
//! d = c_b - c_a lies in the open cone C = K_a ∩ (-K_b) (`closure::pair`). The search, cheapest
//! first:
//!
//! 1. **Normals** (`cone`): C is empty iff the angle between n_a and -n_b is at least
//!    2 atan(mu), and then no placement closes either way (the spread grip needs -C): `not_antipodal`.
//! 2. **Existence** (`clip`): the set of differences d over both regions is a parallelogram (the
//!    Minkowski difference of the two segments) and C is convex, so the closing placements are the
//!    box [0, l_a] x [0, l_b] clipped by C's two half-planes, which are affine in (beta_a, beta_b):
//!    exact 2-D geometry, a convex polygon Q. Empty: `no_force_closure`, unless the opposite cone
//!    -C is met (a spread grip, fingers pushing apart), which closes but is never reachable by
//!    closing jaws: finger a's path from outside would come through the object right behind c_b
//!    (moving from c_b along d enters the object, as d is inside K_b): `jaw_collision`.
//! 3. **Distances**: |d| over Q covers exactly [min, max] (convex function, connected set), both
//!    computed exactly. max < 2 fr: `fingers_too_close`; min > `max_opening_px`: `opening_exceeded`.
//! 4. **Intervals** (`interval_lp`): the widest box of placements all in C and within the
//!    distance limits, certified by its four corners, as one LP; if its distance rows (sound, not
//!    exact) leave no box, a single placement with |d| in the band (a root of a quadratic on a
//!    segment of Q).
//! 5. **Closing** (`sweep`): both fingertip discs travel along the contact line from outside to
//!    their contacts without cutting the object, checked for the whole box with a padded radius; a
//!    box that fails is shrunk towards its centre by bisection ([`SHRINK_BISECTIONS`]). If its
//!    centre fails, cells of Q are refined, the least blocked first (`first_clear`): a cell whose
//!    every placement collides is dropped, a clear placement ends the search and gets the largest
//!    clear box about it. None: `jaw_collision`. Complete to [`REACH_RESOLUTION_PX`]: a placement whose
//!    paths clear the object by twice that is found (within [`REACH_CELL_BUDGET`] cells).
//! 6. **Verification**: the reported contacts, at the box's centre, must pinch (`pair_pinches`) and
//!    pass the exact hull test, which gives epsilon; else `no_force_closure` (only in the hull
//!    test's numerical band).
//!
//! The cone the search uses is narrower than the friction cones by [`PAIR_ANGLE_MARGIN_RAD`], so
//! placements closing by a smaller angle are not found.
//!
//! Not modelled: the jaws' bodies behind their pads; each jaw is its pad, the disc of the swept
//! radius (`jaw_depth_px`, at least fr) about the tip's centre, along the closing line.

mod clip;
mod cone;
mod interval_lp;
mod sweep;

pub use self::cone::{PAIR_ANGLE_MARGIN_RAD, normals_can_be_antipodal};
pub use self::interval_lp::{ROW_MARGIN, TOTAL_WIDTH_WEIGHT};
pub use self::sweep::{OPEN_JAW_TRAVEL, Obstacle};

use self::clip::{Difference, Placements};
use self::cone::DirectionCone;
use self::interval_lp::interval_lp;
use self::sweep::{Approach, Reach};
use super::RegionLine;
use crate::closure::{Contact, pair_min_friction, pair_pinches, wrench_hull_test};
use crate::geometry::{Point2, Vec2};
use crate::lp::{DenseSolver, Lp, LpOutcome, LpStatus, solve_clarabel};
use serde::Serialize;

/// Bisection steps on the factor that shrinks a box towards its centre until its closing paths
/// are clear (the padding shrinks with the box, so smaller boxes clear more), at most: 12, the box
/// then within 1/4096 of the widest clear one of that shape; fewer once a step is worth
/// [`REACH_RESOLUTION_PX`] or less on the box's wider side.
pub const SHRINK_BISECTIONS: usize = 12;

/// The finest pad, px, to which the search for a clear placement refines its cells
/// (`first_clear`): placements whose closing paths clear the object by twice this are found.
/// 0.05 px, a twentieth of a pixel, below any contour's accuracy.
pub const REACH_RESOLUTION_PX: f64 = 0.05;

/// The most cells `first_clear` examines for one pair. A U's inner faces are settled in a handful
/// (blocked with a wide margin); 4096 covers a blocked set's boundary at the finest cells.
pub const REACH_CELL_BUDGET: usize = 4096;

/// Contacts closer than this are one point, px: no contact line. 1e-9.
const COINCIDENT_PX: f64 = 1e-9;

/// What the search needs besides the two regions and the object.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairSettings {
    pub mu: f64,
    pub com: Point2,
    /// rho, the torque scale, px (the triplets' scale, so epsilon compares).
    pub rho: f64,
    /// Fingertip disc radius, px: contacts at least 2 fr apart, discs kept off the object.
    pub finger_radius_px: f64,
    /// The jaw's stroke, px: the contacts at most this far apart. None: no limit.
    pub max_opening_px: Option<f64>,
    /// How far a jaw's pad reaches past its contact across the closing line, px (`sweep`'s pads).
    /// None: the tip's radius.
    pub jaw_depth_px: Option<f64>,
}

impl PairSettings {
    /// The sweep's reach about the tip's centre: the pad's, at least the tip's radius.
    pub(super) fn pad_reach_px(&self) -> f64 {
        self.jaw_depth_px
            .unwrap_or(self.finger_radius_px)
            .max(self.finger_radius_px)
    }
}

/// Why a pair of regions has no parallel-jaw grasp. Outcomes, not errors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PairRejection {
    /// The normals alone rule it out: no direction lies in one friction cone with its opposite in
    /// the other (the angle between n_a and -n_b is at least 2 atan(mu)).
    NotAntipodal,
    /// Antipodal directions exist, but no placement along the regions has its contact line there.
    NoForceClosure,
    /// Every closing placement has its contacts farther apart than `max_opening_px`.
    OpeningExceeded,
    /// Every closing placement has its contacts closer than 2 fr: the pads cannot both fit.
    FingersTooClose,
    /// The fingertips cannot reach the closing placements tried along the contact line from
    /// outside without cutting the object (and always for a pair that closes only by spreading).
    JawCollision,
}

impl PairRejection {
    /// Every reason, in declaration order.
    pub const ALL: [PairRejection; 5] = [
        PairRejection::NotAntipodal,
        PairRejection::NoForceClosure,
        PairRejection::OpeningExceeded,
        PairRejection::FingersTooClose,
        PairRejection::JawCollision,
    ];
}

/// A certified parallel-jaw grasp of a pair of regions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairPlacement {
    /// Reported contact positions along the two regions, px: the intervals' centres.
    pub beta_px: [f64; 2],
    /// Independent contact intervals [lo, hi] along each region, px: every pair of positions from
    /// the two intervals pinches, keeps the distance limits, and is reached without collision.
    pub independent_range_px: [[f64; 2]; 2],
    /// Ferrari-Canny epsilon (L1) at the reported contacts (the hull test, torque scale rho).
    pub epsilon_l1: f64,
    /// The smallest mu that closes the reported contacts (`closure::pair_min_friction`).
    pub min_friction: f64,
    /// |c_b - c_a| at the reported contacts, px: the jaw opening at contact.
    pub opening_px: f64,
}

impl PairPlacement {
    /// The narrower interval's width, px.
    pub fn min_independent_range_px(&self) -> f64 {
        super::narrowest_width_px(&self.independent_range_px)
    }
}

/// The verdict on one pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PairOutcome {
    Valid(PairPlacement),
    Rejected(PairRejection),
}

/// Per-thread workspace: one LP buffer and one dense solver, reused across pairs.
#[derive(Debug, Default)]
pub struct PairSearcher {
    lp: Lp,
    dense: DenseSolver,
    cells: std::collections::BinaryHeap<Cell>,
}

impl PairSearcher {
    pub fn new() -> Self {
        Self::default()
    }

    /// The verdict on regions `a` and `b` of `object` (module doc).
    pub fn search(
        &mut self,
        a: &RegionLine,
        b: &RegionLine,
        object: &Obstacle,
        settings: &PairSettings,
    ) -> PairOutcome {
        use PairRejection::*;
        if !normals_can_be_antipodal(a.normal, b.normal, settings.mu) {
            return PairOutcome::Rejected(NotAntipodal);
        }
        let difference = Difference::new(a, b);
        let whole = Placements::rectangle(Vec2::default(), Vec2::new(a.length_px, b.length_px));
        let alpha_rad = settings.mu.atan() - PAIR_ANGLE_MARGIN_RAD;
        let Some(cone) = DirectionCone::pinch(a.normal, b.normal, alpha_rad) else {
            return PairOutcome::Rejected(NoForceClosure);
        };
        let closing = whole.in_cone(&difference, &cone.half_planes);
        let range = closing
            .distance_range(&difference)
            .filter(|r| r.largest_px > COINCIDENT_PX);
        let Some(range) = range else {
            let spread = whole.in_cone(&difference, &cone.negated().half_planes);
            let spreads = spread
                .distance_range(&difference)
                .is_some_and(|r| r.largest_px > COINCIDENT_PX);
            return PairOutcome::Rejected(if spreads { JawCollision } else { NoForceClosure });
        };
        let closest_px = (2.0 * settings.finger_radius_px).max(COINCIDENT_PX);
        let farthest_px = settings.max_opening_px.unwrap_or(f64::INFINITY);
        if range.largest_px < closest_px {
            return PairOutcome::Rejected(FingersTooClose);
        }
        if range.least_px > farthest_px {
            return PairOutcome::Rejected(OpeningExceeded);
        }
        let limits = [closest_px, farthest_px];
        let boxed = self
            .widest_box(
                &difference,
                [a.length_px, b.length_px],
                &cone,
                limits,
                settings.rho,
            )
            .filter(|r| box_keeps(&difference, *r, &cone, limits))
            .or_else(|| {
                let p = range.placement_between(&difference, closest_px, farthest_px)?;
                Some([[p.x, p.x], [p.y, p.y]])
            });
        let Some(boxed) = boxed else {
            // Rounding at the band's edge: the exact range touches the band, no placement confirms
            // it. The limit the range only just reaches is to blame.
            let too_close = (range.largest_px - closest_px).abs() <= (range.least_px - farthest_px).abs();
            return PairOutcome::Rejected(if too_close {
                FingersTooClose
            } else {
                OpeningExceeded
            });
        };
        let approach = Approach {
            obstacle: object,
            regions: [a, b],
            difference: &difference,
            finger_radius_px: settings.finger_radius_px,
            pad_reach_px: settings.pad_reach_px(),
        };
        let clear = clear_box(&approach, boxed).or_else(|| {
            let p = first_clear(&mut self.cells, &approach, &closing, &cone, limits)?;
            Some(clear_box_around(&approach, p, boxed, &cone, limits))
        });
        let Some(clear) = clear else {
            return PairOutcome::Rejected(JawCollision);
        };
        verified(a, b, clear, settings).map_or(PairOutcome::Rejected(NoForceClosure), PairOutcome::Valid)
    }

    /// The interval LP's box, px, or None when it is infeasible.
    fn widest_box(
        &mut self,
        difference: &Difference,
        lengths_px: [f64; 2],
        cone: &DirectionCone,
        limits_px: [f64; 2],
        rho: f64,
    ) -> Option<[[f64; 2]; 2]> {
        interval_lp(&mut self.lp, difference, lengths_px, cone, limits_px, rho);
        let x: Vec<f64> = match self.dense.solve(&self.lp) {
            Ok(LpStatus::Optimal { .. }) => self.dense.x().to_vec(),
            Ok(_) => return None,
            // A numerical breakdown of the fast path: the reference solver decides.
            Err(_) => match solve_clarabel(&self.lp) {
                Ok(LpOutcome::Optimal { x, .. }) => x,
                _ => return None,
            },
        };
        Some(std::array::from_fn(|i| {
            let (lo, hi) = (
                (x[2 * i] * rho).clamp(0.0, lengths_px[i]),
                (x[2 * i + 1] * rho).clamp(0.0, lengths_px[i]),
            );
            [lo.min(hi), hi.max(lo)]
        }))
    }
}

/// The box, checked exactly after rounding: its four corners' contact lines in the closed
/// (narrowed) cone, and |d| over its parallelogram within the limits.
fn box_keeps(
    difference: &Difference,
    range: [[f64; 2]; 2],
    cone: &DirectionCone,
    limits_px: [f64; 2],
) -> bool {
    let corners = Placements::rectangle(
        Vec2::new(range[0][0], range[1][0]),
        Vec2::new(range[0][1], range[1][1]),
    );
    let in_cone = corners
        .vertices()
        .iter()
        .all(|&p| cone.half_planes.iter().all(|h| h.dot(difference.at(p)) >= 0.0));
    in_cone
        && corners
            .distance_range(difference)
            .is_some_and(|r| r.least_px >= limits_px[0] && r.largest_px <= limits_px[1])
}

/// The largest box towards `range`'s centre whose closing paths are clear, or None when even its
/// centre collides.
fn clear_box(approach: &Approach, range: [[f64; 2]; 2]) -> Option<[[f64; 2]; 2]> {
    let scaled = |f: f64| {
        range.map(|[lo, hi]| {
            let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo) * f);
            [mid - half, mid + half]
        })
    };
    let clear = |f: f64| approach.is_clear(scaled(f));
    if !clear(0.0) {
        return None;
    }
    let half_px = range.iter().fold(0.0, |m: f64, [lo, hi]| m.max(0.5 * (hi - lo)));
    Some(scaled(largest_holding(clear, half_px)))
}

/// The largest factor in [0, 1] for which `holds` (true at 0), to [`SHRINK_BISECTIONS`] halvings
/// or until the factor's bracket is worth at most [`REACH_RESOLUTION_PX`] on a box side of
/// half-width `half_px` (the sweep's own resolution: a finer box size would not be meant).
fn largest_holding(holds: impl Fn(f64) -> bool, half_px: f64) -> f64 {
    if holds(1.0) {
        return 1.0;
    }
    let (mut good, mut bad) = (0.0, 1.0);
    for _ in 0..SHRINK_BISECTIONS {
        if (bad - good) * half_px <= REACH_RESOLUTION_PX {
            break;
        }
        let mid = 0.5 * (good + bad);
        if holds(mid) {
            good = mid;
        } else {
            bad = mid;
        }
    }
    good
}

/// The first placement of Q within the distance limits whose closing paths are clear, by
/// refining cells of Q's bounding box: a cell the sweep proves blocked as a whole is dropped,
/// otherwise its placement nearest the middle of the band is tried exactly, and an unsure cell is
/// split in four until its sweep's pad is below [`REACH_RESOLUTION_PX`]. Cells are taken least
/// blocked first (by how deep their parent's tried placement cut), which finds a clear placement
/// after a few cells where one exists; proving that none does takes the same cells in any order.
/// Complete to that resolution: a placement whose paths clear the object by twice the finest pad
/// lies in cells never dropped, and the finest of them has a tried placement that clears. At most
/// [`REACH_CELL_BUDGET`] cells are examined.
fn first_clear(
    cells: &mut std::collections::BinaryHeap<Cell>,
    approach: &Approach,
    closing: &Placements,
    cone: &DirectionCone,
    limits_px: [f64; 2],
) -> Option<Vec2> {
    let difference = approach.difference;
    let v = closing.vertices();
    let lo = v.iter().fold(Vec2::new(f64::INFINITY, f64::INFINITY), |m, p| {
        Vec2::new(m.x.min(p.x), m.y.min(p.y))
    });
    let hi = v
        .iter()
        .fold(Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY), |m, p| {
            Vec2::new(m.x.max(p.x), m.y.max(p.y))
        });
    // Best first: the cells whose parent's tried placement cut least deep, coarser ones first
    // among equals (a clear placement is found after few cells; exhausting Q costs the same).
    cells.clear();
    cells.push(Cell {
        shortfall_px: 0.0,
        depth: 0,
        lo,
        hi,
    });
    let mut examined = 0;
    while let Some(Cell { depth, lo, hi, .. }) = cells.pop() {
        examined += 1;
        if examined > REACH_CELL_BUDGET {
            return None;
        }
        let part = Placements::rectangle(lo, hi).in_cone(difference, &cone.half_planes);
        let Some(range) = part.distance_range(difference) else {
            continue;
        };
        if range.largest_px < limits_px[0] || range.least_px > limits_px[1] {
            continue;
        }
        let cell = [[lo.x, hi.x], [lo.y, hi.y]];
        let Reach::Unsure { pad_px } = approach.reach(cell) else {
            continue;
        };
        let Some(p) = range.placement_between(difference, limits_px[0], limits_px[1]) else {
            continue;
        };
        let shortfall_px = approach.shortfall_px(p);
        if shortfall_px <= 0.0 {
            return Some(p);
        }
        if pad_px > REACH_RESOLUTION_PX {
            let mid = (lo + hi) * 0.5;
            let depth = depth + 1;
            cells.extend(
                [
                    (lo, mid),
                    (Vec2::new(mid.x, lo.y), Vec2::new(hi.x, mid.y)),
                    (Vec2::new(lo.x, mid.y), Vec2::new(mid.x, hi.y)),
                    (mid, hi),
                ]
                .map(|(lo, hi)| Cell {
                    shortfall_px,
                    depth,
                    lo,
                    hi,
                }),
            );
        }
    }
    None
}

/// A cell of [`first_clear`]'s refinement, ordered for its max-heap: least shortfall, then least
/// depth, first.
#[derive(Clone, Copy, Debug)]
struct Cell {
    shortfall_px: f64,
    depth: u32,
    lo: Vec2,
    hi: Vec2,
}

impl Cell {
    fn key(&self) -> (f64, u32) {
        (self.shortfall_px, self.depth)
    }
}

impl PartialEq for Cell {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == std::cmp::Ordering::Equal
    }
}

impl Eq for Cell {}

impl PartialOrd for Cell {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Cell {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        let ((a, i), (b, j)) = (self.key(), other.key());
        b.total_cmp(&a).then(j.cmp(&i))
    }
}

/// The largest box about the clear placement `p`, of the interval LP box's shape, that keeps the
/// cone and the distance limits and whose closing paths are clear (bisection on its size, as in
/// [`clear_box`]); at worst the placement alone.
fn clear_box_around(
    approach: &Approach,
    p: Vec2,
    shape: [[f64; 2]; 2],
    cone: &DirectionCone,
    limits_px: [f64; 2],
) -> [[f64; 2]; 2] {
    let centre = [p.x, p.y];
    let half: [f64; 2] = std::array::from_fn(|i| {
        let wanted = 0.5 * (shape[i][1] - shape[i][0]);
        wanted
            .min(centre[i])
            .min(approach.regions[i].length_px - centre[i])
            .max(0.0)
    });
    let scaled = |f: f64| -> [[f64; 2]; 2] {
        std::array::from_fn(|i| [centre[i] - half[i] * f, centre[i] + half[i] * f])
    };
    let holds = |f: f64| {
        let range = scaled(f);
        box_keeps(approach.difference, range, cone, limits_px) && approach.is_clear(range)
    };
    scaled(largest_holding(holds, half[0].max(half[1])))
}

/// The placement at the box's centre, if it pinches and the hull test agrees.
fn verified(
    a: &RegionLine,
    b: &RegionLine,
    range: [[f64; 2]; 2],
    settings: &PairSettings,
) -> Option<PairPlacement> {
    let beta_px = range.map(|[lo, hi]| 0.5 * (lo + hi));
    let contacts: [Contact; 2] = [a.contact(beta_px[0]), b.contact(beta_px[1])];
    if !pair_pinches(&contacts[0], &contacts[1], settings.mu) {
        return None;
    }
    let hull = wrench_hull_test(&contacts, settings.mu, settings.com, settings.rho).ok()?;
    hull.force_closure.then(|| PairPlacement {
        beta_px,
        independent_range_px: range,
        epsilon_l1: hull.epsilon_l1,
        min_friction: pair_min_friction(&contacts[0], &contacts[1]).unwrap_or(f64::INFINITY),
        opening_px: contacts[0].point.distance(contacts[1].point),
    })
}

#[cfg(test)]
mod tests;
