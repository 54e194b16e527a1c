//! Two-finger grasps for a planned polygon: every pair of distinct grasping regions searched for a
//! parallel jaw ([`crate::search::pair`]), split into valid, best and rejected in the shape of the
//! three-finger lists ([`crate::grasps`]).
//!
//! Pairs are enumerated as i < j over region ids, searched in parallel (rayon) with one
//! [`PairSearcher`] workspace per thread and collected in enumeration order, so the output does
//! not depend on the thread count. A valid entry has two contacts at the centres of its certified
//! intervals (each contact's `independent_range_px`), its focus at the contact line's midpoint
//! (both lines of action lie on that line), `quality.epsilon_l1` from the exact hull test at the
//! contacts, `min_friction` in closed form and `score` per `rank_by`; a rejected one its reason
//! and the contacts at the regions' midpoints. `valid`, `best`, `rejected` and the counts follow
//! `max_valid`, `best` and `max_rejected` as for triplets. There are m (m - 1) / 2 pairs of m
//! regions, so no cap like `max_triplets` is needed.

use crate::cancel::Cancel;
use crate::closure::Contact;
use crate::grasps::{
    Grasp, GraspPlan, ObjectFrame, Quality, Verdict, contact_entry, entries_to_make, rank_score, region_line,
};
use crate::params::{PlanParams, RankBy};
use crate::regions::Region;
use crate::search::RegionLine;
use crate::search::pair::{Obstacle, PairOutcome, PairPlacement, PairRejection, PairSearcher, PairSettings};
use rayon::prelude::*;

/// What `valid` is sorted by, per `rank_by`.
fn score(p: &PairPlacement, rank_by: RankBy) -> f64 {
    rank_score(rank_by, p.epsilon_l1, p.min_independent_range_px())
}

/// A last word on each certified pair from beyond the image plane (the lift's 3-D check of RGB-D
/// and stereo scenes, [`crate::lift::pair_in_3d`]): the reported contacts in, a reason to reject
/// the pair out, or None to keep it.
pub type PairCheck<'a> = &'a (dyn Fn(&[Contact; 2]) -> Option<PairRejection> + Sync);

/// Plan every pair of `regions` of `object` (its polygon, and its neighbours in the scene) for a
/// parallel jaw, each certified pair put to `check` when given; `None` once `cancel` is raised
/// (checked between pairs).
pub fn plan_pairs_until(
    regions: &[Region],
    object: &Obstacle,
    frame: ObjectFrame,
    params: &PlanParams,
    check: Option<PairCheck>,
    cancel: &Cancel,
) -> Option<GraspPlan> {
    let mut plan = GraspPlan::default();
    let lines: Vec<RegionLine> = regions.iter().map(region_line).collect();
    let settings = PairSettings {
        mu: params.friction,
        com: frame.com,
        rho: frame.rho,
        finger_radius_px: params.finger_radius_px,
        max_opening_px: params.max_opening_px,
        jaw_depth_px: params.jaw_depth_px,
    };
    let m = regions.len();
    let pairs: Vec<[usize; 2]> = (0..m).flat_map(|a| (a + 1..m).map(move |b| [a, b])).collect();
    plan.pairs = pairs.len();
    let outcomes: Vec<PairOutcome> = pairs
        .par_iter()
        .map_init(PairSearcher::new, |searcher, &[a, b]| {
            (!cancel.is_cancelled()).then(|| {
                let outcome = searcher.search(&lines[a], &lines[b], object, &settings);
                match (outcome, check) {
                    (PairOutcome::Valid(p), Some(check)) => {
                        let contacts = [lines[a].contact(p.beta_px[0]), lines[b].contact(p.beta_px[1])];
                        check(&contacts).map_or(outcome, PairOutcome::Rejected)
                    }
                    _ => outcome,
                }
            })
        })
        .collect::<Option<Vec<_>>>()?;
    let mut found: Vec<(usize, [usize; 2], PairPlacement)> = Vec::new();
    for (id, (&pair, outcome)) in pairs.iter().zip(outcomes).enumerate() {
        match outcome {
            PairOutcome::Valid(placement) => found.push((id, pair, placement)),
            PairOutcome::Rejected(reason) => plan.reject(id, &pair, reason.into(), regions, frame, params),
        }
    }
    // Stable on (score descending, region ids), as for triplets.
    found.sort_by(|a, b| {
        score(&b.2, params.rank_by)
            .total_cmp(&score(&a.2, params.rank_by))
            .then(a.1.cmp(&b.1))
    });
    let entries: Vec<Grasp> = found[..entries_to_make(found.len(), params)]
        .iter()
        .map(|&(id, pair, p)| valid_pair(id, pair, &p, regions, frame, params))
        .collect();
    plan.list_valid(found.len(), entries, params);
    Some(plan)
}

fn valid_pair(
    id: usize,
    pair: [usize; 2],
    p: &PairPlacement,
    regions: &[Region],
    frame: ObjectFrame,
    params: &PlanParams,
) -> Grasp {
    let contacts: Vec<_> = (0..2)
        .map(|i| contact_entry(pair[i], &regions[pair[i]], p.beta_px[i], frame, params.friction))
        .collect();
    let focus = (contacts[0].point + contacts[1].point) * 0.5;
    Grasp {
        id,
        regions: pair.to_vec(),
        contacts,
        verdict: Verdict::Valid {
            focus,
            quality: Quality {
                epsilon_l1: p.epsilon_l1,
                min_independent_range_px: p.min_independent_range_px(),
                min_friction: Some(p.min_friction),
                score: score(p, params.rank_by),
            },
            independent_range_px: p.independent_range_px.to_vec(),
        },
        approach: None,
        jaws: None,
    }
}
