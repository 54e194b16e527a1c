//! Step 4 of the search, verification: the reported contacts sit at the centre of the certified box
//! and the exact wrench-hull test must call them force-closure; it gives epsilon.

use super::boxes::BoxCert;
use super::{Placement, RegionLine, SearchSettings, regions_at};
use crate::closure::wrench_hull_test;

/// Step 4: contacts at the box centre, accepted only if the exact hull test says force-closure.
pub(super) fn verified(
    regions: &[RegionLine; 3],
    settings: &SearchSettings,
    boxed: BoxCert,
) -> Option<Placement> {
    let beta_px = boxed.range.map(|r| 0.5 * (r[0] + r[1]));
    let contacts = regions_at(regions, beta_px);
    let test = wrench_hull_test(&contacts, settings.mu, settings.com, settings.rho).ok()?;
    test.force_closure.then_some(Placement {
        beta_px,
        independent_range_px: boxed.range,
        focus: boxed.cert.focus,
        epsilon_l1: test.epsilon_l1,
    })
}
