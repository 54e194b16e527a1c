//! Parallel-jaw pair search benchmark (issue 16): every pair of grasping regions of a polygon with
//! 10, 20, 40 and 80 regions, searched one after the other on one thread, with the verdicts counted.
//!
//! `cargo bench --bench pairs` prints one table (no criterion: the figure is a median over repeated
//! runs of the whole pair set, timed with `Instant`). Inputs: a regular polygon of circumradius 200
//! px (convex: few antipodal pairs, no collisions) and a star with as many sides (radii alternating
//! 200 and 140 px: non-convex, its inner sides' pairs are swept for collisions), one region per
//! side, fr = 6 px off each corner, mu = 0.5 (the planner's defaults), no opening limit. The
//! issue's target: an 80-region object's 3,160 pairs in under 5 ms on one core.
//!
//! A second table times whole plans of the same objects through the planners
//! (`jaw_grasps::plan_pairs_until` with `fingers=2`: the search in parallel, the ranking and every
//! valid entry made; beside it `grasps::plan_grasps_until`, the three-finger planner, on the same
//! regions, as the baseline measured in the same run): median of [`PLAN_RUNS`] plans.

use graspd::cancel::Cancel;
use graspd::geometry::{Point2, Vec2};
use graspd::grasps::{ObjectFrame, plan_grasps_until};
use graspd::jaw_grasps::plan_pairs_until;
use graspd::params::PlanParams;
use graspd::regions::Region;
use graspd::search::RegionLine;
use graspd::search::pair::{Obstacle, PairOutcome, PairSearcher, PairSettings};
use graspd::search::{Prunes, Solver};
use std::collections::BTreeMap;
use std::hint::black_box;
use std::time::Instant;

const REGIONS: &[usize] = &[10, 20, 40, 80];
const FINGER_RADIUS_PX: f64 = 6.0;
const MU: f64 = 0.5;
/// Timed runs of the whole pair set; the median is reported.
const RUNS: usize = 51;
/// Timed whole plans per object and planner; the median is reported.
const PLAN_RUNS: usize = 11;

/// `sides` vertices about (300, 300), ccw as displayed (raw angle decreasing, y down).
fn polygon(sides: usize, radii: [f64; 2]) -> Vec<Point2> {
    (0..sides)
        .map(|i| {
            let a = -(i as f64) * std::f64::consts::TAU / sides as f64;
            Point2::new(300.0, 300.0) + Vec2::new(a.cos(), a.sin()) * radii[i % 2]
        })
        .collect()
}

/// One region per side, fr off each corner (every side of these polygons is longer than 2 fr).
fn regions_of(vertices: &[Point2]) -> Vec<RegionLine> {
    let next = vertices.iter().cycle().skip(1);
    vertices
        .iter()
        .zip(next)
        .map(|(&a, &b)| {
            let tangent = (b - a) / a.distance(b);
            RegionLine {
                start: a + tangent * FINGER_RADIUS_PX,
                tangent,
                length_px: a.distance(b) - 2.0 * FINGER_RADIUS_PX,
                normal: tangent.inward_normal_of_ccw_tangent(),
            }
        })
        .collect()
}

/// The planners' regions for the same sides.
fn planner_regions(lines: &[RegionLine]) -> Vec<Region> {
    lines
        .iter()
        .enumerate()
        .map(|(i, r)| Region {
            segment: i,
            start: r.start,
            end: r.at(r.length_px),
            length_px: r.length_px,
            inward_normal: r.normal,
            offset_px: FINGER_RADIUS_PX,
        })
        .collect()
}

/// Median ms of `PLAN_RUNS` runs of `plan`.
fn median_ms(mut plan: impl FnMut()) -> f64 {
    let mut times: Vec<f64> = (0..PLAN_RUNS)
        .map(|_| {
            let start = Instant::now();
            plan();
            start.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[PLAN_RUNS / 2]
}

fn whole_plans() {
    println!();
    println!(
        "| object | regions | pairs | two fingers ms | valid pairs | triplets | three fingers ms | valid triplets | ratio |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    let never = Cancel::default();
    for (name, inner) in [("regular polygon", 200.0), ("star", 140.0)] {
        for &n in REGIONS {
            let vertices = polygon(n, [200.0, inner]);
            let regions = planner_regions(&regions_of(&vertices));
            let com = vertices.iter().fold(Point2::default(), |s, &v| s + v) / n as f64;
            let rho = vertices.iter().fold(0.0, |r: f64, v| r.max(v.distance(com)));
            let frame = ObjectFrame {
                com,
                rho,
                cone_length_px: 40.0,
            };
            let two = PlanParams {
                fingers: 2,
                ..PlanParams::default()
            };
            let three = PlanParams::default();
            let object = Obstacle::new(&vertices);
            let pairs =
                plan_pairs_until(&regions, &object, frame, &two, None, &never).expect("not cancelled");
            let triplets = plan_grasps_until(&regions, frame, &three, Solver::Dense, Prunes::On, &never)
                .expect("not cancelled");
            let two_ms = median_ms(|| {
                black_box(plan_pairs_until(&regions, &object, frame, &two, None, &never));
            });
            let three_ms = median_ms(|| {
                black_box(plan_grasps_until(
                    &regions,
                    frame,
                    &three,
                    Solver::Dense,
                    Prunes::On,
                    &never,
                ));
            });
            println!(
                "| {name} | {n} | {} | {two_ms:.3} | {} | {} | {three_ms:.2} | {} | {:.1} |",
                pairs.pairs,
                pairs.valid_total,
                triplets.triplets,
                triplets.valid_total,
                three_ms / two_ms
            );
        }
    }
}

fn main() {
    println!("| object | regions | pairs | median ms | pairs / s | valid | verdicts |");
    println!("|---|---:|---:|---:|---:|---:|---|");
    for (name, inner) in [("regular polygon", 200.0), ("star", 140.0)] {
        for &n in REGIONS {
            let vertices = polygon(n, [200.0, inner]);
            let regions = regions_of(&vertices);
            assert!(
                regions.iter().all(|r| r.length_px > 0.0),
                "{name} {n}: a side too short for a region"
            );
            let com = vertices.iter().fold(Point2::default(), |s, &v| s + v) / n as f64;
            let rho = vertices.iter().fold(0.0, |r: f64, v| r.max(v.distance(com)));
            let settings = PairSettings {
                mu: MU,
                com,
                rho,
                finger_radius_px: FINGER_RADIUS_PX,
                max_opening_px: None,
                jaw_depth_px: None,
            };
            let object = Obstacle::new(&vertices);
            let mut searcher = PairSearcher::new();
            let mut verdicts = BTreeMap::new();
            let run = |searcher: &mut PairSearcher, verdicts: Option<&mut BTreeMap<String, usize>>| {
                let mut counts = verdicts;
                for i in 0..n {
                    for j in i + 1..n {
                        let outcome =
                            black_box(searcher.search(&regions[i], &regions[j], &object, &settings));
                        if let Some(c) = counts.as_deref_mut() {
                            let key = match outcome {
                                PairOutcome::Valid(_) => "valid".to_owned(),
                                PairOutcome::Rejected(r) => {
                                    serde_json::to_value(r).unwrap().as_str().unwrap().to_owned()
                                }
                            };
                            *c.entry(key).or_insert(0) += 1;
                        }
                    }
                }
            };
            run(&mut searcher, Some(&mut verdicts));
            let mut times_ms: Vec<f64> = (0..RUNS)
                .map(|_| {
                    let start = Instant::now();
                    run(&mut searcher, None);
                    start.elapsed().as_secs_f64() * 1e3
                })
                .collect();
            times_ms.sort_by(f64::total_cmp);
            let median_ms = times_ms[RUNS / 2];
            let pairs = n * (n - 1) / 2;
            let valid = verdicts.get("valid").copied().unwrap_or(0);
            let others: Vec<String> = verdicts
                .iter()
                .filter(|(k, _)| k.as_str() != "valid")
                .map(|(k, v)| format!("{k} {v}"))
                .collect();
            println!(
                "| {name} | {n} | {pairs} | {median_ms:.3} | {:.0} | {valid} | {} |",
                pairs as f64 / (median_ms / 1e3),
                others.join(", ")
            );
        }
    }
    whole_plans();
}
