//! Step 3 of the search, the box: solve the box LP, read the focus and the intervals, and check the
//! certificate exactly at the box's eight corners (cone conditions linear in each contact,
//! orientation conditions bilinear in pairs of them, so the corners decide the box); a box that fails
//! is shrunk towards its anchor by bisection on one common factor.

use super::box_lp::{Anchor, ConeRows, box_lp};
use super::focus::orientation_at;
use super::pair_limits::PairLimits;
use super::{RegionLine, SearchSettings, Searcher, regions_at};
use crate::closure::{Certificate, certificate_holds_with_cones};
use crate::cones::cone_edges;
use crate::geometry::{Point2, Vec2};

/// Bisection steps on the factor that shrinks a box towards its anchor until one certificate
/// covers it (the certified factors form an interval [0, f*], since smaller boxes are subsets).
pub const SHRINK_BISECTIONS: usize = 24;

/// A box of finger positions and the certificate that covers all of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct BoxCert {
    pub range: [[f64; 2]; 3],
    pub cert: Certificate,
}

impl Searcher {
    /// Step 3: the widest box of positions certified by one focus with signs `signs`, satisfying
    /// `limits` at its corners, or None when the LP is infeasible.
    pub(super) fn independent_box(
        &mut self,
        regions: &[RegionLine; 3],
        settings: &SearchSettings,
        signs: [i8; 3],
        anchor: Option<&Anchor>,
        limits: &PairLimits,
    ) -> Option<BoxCert> {
        box_lp(
            &mut self.lp,
            regions,
            settings,
            signs,
            anchor,
            limits,
            ConeRows::BindingEnd,
        );
        self.solve(settings.solver)?;
        let rho = settings.rho;
        let mu = settings.mu;
        let x = &self.x;
        let focus = settings.com + Vec2::new(x[0], x[1]) * rho;
        let range: [[f64; 2]; 3] = std::array::from_fn(|i| {
            let l = regions[i].length_px;
            let (lo, hi) = (
                (x[2 + 2 * i] * rho).clamp(0.0, l),
                (x[3 + 2 * i] * rho).clamp(0.0, l),
            );
            [lo.min(hi), hi.max(lo)]
        });
        let centre = regions_at(regions, range.map(|r| 0.5 * (r[0] + r[1])));
        // With an anchor, the LP kept the focus consistent with its orientation, and the box holds
        // the anchor, so halving towards it must end in a certified box; without one, the box
        // centre decides the orientation and the halving goes towards it.
        let (orientation, towards) = match anchor {
            Some(a) => (a.orientation, a.beta_px),
            None => (
                orientation_at(focus, signs, &centre)?,
                range.map(|r| 0.5 * (r[0] + r[1])),
            ),
        };
        let full = BoxCert {
            range,
            cert: Certificate {
                focus,
                signs,
                orientation,
                slack: 0.0,
            },
        };
        let mut check = BoxCheck::new(regions, mu);
        if check.certified(&full) {
            return Some(full);
        }
        let shrunk = |f: f64| BoxCert {
            range: std::array::from_fn(|i| {
                let t = towards[i];
                [t + f * (full.range[i][0] - t), t + f * (full.range[i][1] - t)]
            }),
            cert: full.cert,
        };
        let (mut good, mut bad) = (0.0, 1.0);
        for _ in 0..SHRINK_BISECTIONS {
            let mid = 0.5 * (good + bad);
            if check.certified(&shrunk(mid)) {
                good = mid;
            } else {
                bad = mid;
            }
        }
        let boxed = shrunk(good);
        check.certified(&boxed).then_some(boxed)
    }
}

/// Checks boxes of finger positions on three regions against their certificates.
struct BoxCheck<'a> {
    regions: &'a [RegionLine; 3],
    /// Each region's cone edges: its normal is fixed, so they are the same at every corner.
    cones: [[Vec2; 2]; 3],
    mu: f64,
    /// The corner that failed last: the bisection's failing boxes mostly fail there again, so it
    /// is checked first (all eight still decide a box that holds).
    first: usize,
}

impl<'a> BoxCheck<'a> {
    fn new(regions: &'a [RegionLine; 3], mu: f64) -> Self {
        Self {
            regions,
            cones: regions.each_ref().map(|r| cone_edges(r.normal, mu)),
            mu,
            first: 0,
        }
    }

    /// The certificate holds at all eight corners of the box, hence on all of it: its cone
    /// conditions are linear in each c_i and its orientation conditions bilinear in (c_i, c_j).
    fn certified(&mut self, boxed: &BoxCert) -> bool {
        let ends: [[Point2; 2]; 3] = std::array::from_fn(|i| boxed.range[i].map(|b| self.regions[i].at(b)));
        for k in 0..8 {
            let corner = (self.first + k) % 8;
            let points = std::array::from_fn(|i| ends[i][(corner >> i) & 1]);
            if !certificate_holds_with_cones(&boxed.cert, &points, &self.cones, self.mu) {
                self.first = corner;
                return false;
            }
        }
        true
    }
}
