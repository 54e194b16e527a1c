//! Grasp planning benchmark: the exact closure primitives, the per-triplet search, and whole plans
//! on silhouettes and drawn polygons, one thread and all cores, against the vision stages of the
//! same inputs and against a clarabel, no-prune search measured in the same run.
//!
//! `cargo bench --bench grasps` runs criterion, then prints the summary tables. Inputs: random
//! contact triplets (fixed seed) for the primitives; every triplet of a 12-side star for the
//! search; the project's test images (tests/data/images) and, when ../shared/data is present, the
//! real MPEG-7 silhouettes read there; regular polygons with 10, 20, 40 and 80 sides, one
//! grasping region per side (built directly, 2 px off each corner), for the scaling rows.

mod common;

use common::{manifest, median_ms};
use criterion::{BenchmarkId, Criterion};
use graspd::closure::{Contact, find_certificate, wrench_hull_test};
use graspd::geometry::{Point2, Vec2};
use graspd::grasps::{ObjectFrame, plan_grasps, plan_grasps_with, triplet_count};
use graspd::params::PlanParams;
use graspd::pipeline::{plan_gray, vision};
use graspd::regions::Region;
use graspd::search::{Prunes, RegionLine, SearchSettings, Searcher, Solver};
use std::hint::black_box;
use std::time::Duration;

/// Test images of tests/data/images, by file stem.
const TEST_IMAGES: &[&str] = &["ring", "wrench", "hammer"];
/// Real MPEG-7 silhouettes of ../shared/data/silhouettes_mpeg7, when present.
const SHARED_SILHOUETTES: &[&str] = &["horseshoe-1", "hammer-1", "bell-1"];
const POLYGON_REGIONS: &[usize] = &[10, 20, 40, 80];
/// The clarabel baseline is slow: only these sizes.
const BASELINE_REGIONS: &[usize] = &[10, 20, 40];
const PRIMITIVE_SAMPLES: usize = 1000;

/// A deterministic uniform generator in [0, 1) (64-bit LCG, top 53 bits).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Random three-contact grasps on the unit circle with inward normals tilted up to 0.5 rad.
fn random_grasps(count: usize) -> Vec<[Contact; 3]> {
    let mut rng = Lcg(7);
    (0..count)
        .map(|_| {
            std::array::from_fn(|_| {
                let a = rng.next() * std::f64::consts::TAU;
                let tilt = (rng.next() - 0.5) * 1.0;
                let point = Point2::new(100.0 * a.cos(), 100.0 * a.sin());
                let n = Vec2::new(-(a + tilt).cos(), -(a + tilt).sin());
                Contact {
                    point,
                    inward_normal: n,
                }
            })
        })
        .collect()
}

/// Regions on the sides of a ccw-as-displayed polygon, 2 px off each corner, com and rho.
fn polygon_regions(vertices: &[Point2]) -> (Vec<Region>, ObjectFrame) {
    let n = vertices.len();
    let com = vertices.iter().fold(Point2::new(0.0, 0.0), |a, v| a + *v) / n as f64;
    let regions = (0..n)
        .filter_map(|i| {
            let (a, b) = (vertices[i], vertices[(i + 1) % n]);
            let t = (b - a).normalized()?;
            let length_px = a.distance(b) - 4.0;
            (length_px > 0.0).then(|| Region {
                segment: i,
                start: a + t * 2.0,
                end: b - t * 2.0,
                length_px,
                inward_normal: t.inward_normal_of_ccw_tangent(),
                offset_px: 2.0,
            })
        })
        .collect();
    let rho = vertices.iter().map(|v| v.distance(com)).fold(0.0, f64::max);
    let frame = ObjectFrame {
        com,
        rho,
        cone_length_px: rho / 5.0,
    };
    (regions, frame)
}

/// A regular polygon of `sides` sides, radius 200 px, ccw as displayed (y down).
fn regular(sides: usize) -> Vec<Point2> {
    (0..sides)
        .map(|i| {
            let a = -(i as f64) * std::f64::consts::TAU / sides as f64;
            Point2::new(300.0 + 200.0 * a.cos(), 300.0 + 200.0 * a.sin())
        })
        .collect()
}

/// Every triplet of a 12-point star (radii alternating 1 and 0.6) as search input.
fn star_triplets() -> (Vec<[RegionLine; 3]>, SearchSettings) {
    let vertices: Vec<Point2> = (0..12)
        .map(|i| {
            let a = -(i as f64) * std::f64::consts::TAU / 12.0;
            let r = if i % 2 == 0 { 200.0 } else { 120.0 };
            Point2::new(300.0 + r * a.cos(), 300.0 + r * a.sin())
        })
        .collect();
    let (regions, frame) = polygon_regions(&vertices);
    let lines: Vec<RegionLine> = regions
        .iter()
        .map(|r| RegionLine {
            start: r.start,
            tangent: (r.end - r.start).normalized().unwrap_or(Vec2::new(1.0, 0.0)),
            length_px: r.length_px,
            normal: r.inward_normal,
        })
        .collect();
    let m = lines.len();
    let mut out = Vec::new();
    for a in 0..m {
        for b in a + 1..m {
            for c in b + 1..m {
                out.push([lines[a], lines[b], lines[c]]);
            }
        }
    }
    let settings = SearchSettings {
        mu: 0.5,
        com: frame.com,
        rho: frame.rho,
        finger_radius_px: 5.0,
        max_hand_span_px: None,
        solver: Solver::Dense,
        prunes: Prunes::On,
    };
    (out, settings)
}

fn one_thread() -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a one-thread pool")
}

fn bench(c: &mut Criterion) {
    let params = PlanParams::default();
    let single = one_thread();

    let grasps = random_grasps(PRIMITIVE_SAMPLES);
    let mut g = c.benchmark_group("primitives");
    g.sample_size(20).measurement_time(Duration::from_secs(2));
    g.bench_function("hull_test_x1000", |b| {
        b.iter(|| {
            grasps
                .iter()
                .filter(|c| {
                    wrench_hull_test(black_box(&c[..]), 0.5, Point2::new(0.0, 0.0), 100.0)
                        .is_ok_and(|t| t.force_closure)
                })
                .count()
        })
    });
    g.bench_function("certificate_x1000", |b| {
        b.iter(|| {
            grasps
                .iter()
                .filter(|c| find_certificate(black_box(c), 0.5).is_some())
                .count()
        })
    });
    let (triplets, settings) = star_triplets();
    g.bench_function("search_star12", |b| {
        let mut searcher = Searcher::new();
        b.iter(|| {
            triplets
                .iter()
                .map(|t| searcher.search(black_box(t), &settings))
                .filter(|o| matches!(o, graspd::search::Outcome::Valid(_)))
                .count()
        })
    });
    g.finish();

    let mut g = c.benchmark_group("silhouettes");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(300));
    for (name, path) in silhouettes() {
        let gray = image::open(&path).expect("silhouette decodes").to_luma8();
        let picture = common::picture_of(&gray);
        g.bench_function(BenchmarkId::new("vision", &name), |b| {
            b.iter(|| vision(common::scene_input(black_box(&picture)), &params).expect("plans"))
        });
        g.bench_function(BenchmarkId::new("plan_1t", &name), |b| {
            b.iter(|| single.install(|| plan_gray(black_box(&gray), None, &params).expect("plans")))
        });
        g.bench_function(BenchmarkId::new("plan_all", &name), |b| {
            b.iter(|| plan_gray(black_box(&gray), None, &params).expect("plans"))
        });
    }
    g.finish();

    let mut g = c.benchmark_group("polygons");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(300));
    for &sides in POLYGON_REGIONS {
        let (regions, frame) = polygon_regions(&regular(sides));
        g.bench_function(BenchmarkId::new("plan_1t", sides), |b| {
            b.iter(|| single.install(|| plan_grasps(black_box(&regions), frame, &params)))
        });
        g.bench_function(BenchmarkId::new("plan_all", sides), |b| {
            b.iter(|| plan_grasps(black_box(&regions), frame, &params))
        });
        if BASELINE_REGIONS.contains(&sides) {
            g.bench_function(BenchmarkId::new("clarabel_1t", sides), |b| {
                b.iter(|| {
                    single.install(|| {
                        plan_grasps_with(black_box(&regions), frame, &params, Solver::Clarabel, Prunes::Off)
                    })
                })
            });
        }
    }
    g.finish();
}

/// (name, path) of every silhouette input: the test images, then the shared ones that exist.
fn silhouettes() -> Vec<(String, std::path::PathBuf)> {
    let own = TEST_IMAGES.iter().map(|name| {
        (
            name.to_string(),
            manifest().join(format!("tests/data/images/{name}.png")),
        )
    });
    let shared = SHARED_SILHOUETTES.iter().filter_map(|name| {
        let path = manifest().join(format!("../shared/data/silhouettes_mpeg7/mpeg7_{name}.png"));
        path.exists().then(|| (format!("mpeg7_{name}"), path))
    });
    own.chain(shared).collect()
}

fn cell(x: Option<f64>) -> String {
    x.map_or("-".to_string(), |v| format!("{v:.3}"))
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    bench(&mut c);
    c.final_summary();

    let (triplets, _) = star_triplets();
    println!("\nprimitives (medians)");
    let per_second =
        |ms: Option<f64>, n: usize| ms.map_or("-".into(), |v| format!("{:.0}", n as f64 / (v / 1e3)));
    let hull = median_ms("primitives", "hull_test_x1000");
    let cert = median_ms("primitives", "certificate_x1000");
    let search = median_ms("primitives", "search_star12");
    println!("hull tests / s:        {}", per_second(hull, PRIMITIVE_SAMPLES));
    println!("certificates / s:      {}", per_second(cert, PRIMITIVE_SAMPLES));
    println!(
        "triplets searched / s: {} ({} triplets of a 12-point star in {} ms)",
        per_second(search, triplets.len()),
        triplets.len(),
        cell(search)
    );

    println!("\nsilhouettes: medians in ms; ratio = plan (1 thread) / vision stages");
    println!(
        "{:<14} {:>9} {:>9} {:>9} {:>7}",
        "input", "vision", "plan_1t", "plan_all", "ratio"
    );
    for (name, _) in silhouettes() {
        let m = ["vision", "plan_1t", "plan_all"].map(|s| median_ms("silhouettes", &format!("{s}/{name}")));
        let ratio = match (m[1], m[0]) {
            (Some(a), Some(v)) if v > 0.0 => format!("{:.0}", a / v),
            _ => "-".into(),
        };
        println!(
            "{:<14} {:>9} {:>9} {:>9} {:>7}",
            name,
            cell(m[0]),
            cell(m[1]),
            cell(m[2]),
            ratio
        );
    }

    println!("\npolygons (one region per side): medians in ms; speedup = clarabel_1t / plan_1t");
    println!(
        "{:<8} {:>9} {:>9} {:>9} {:>11} {:>12} {:>8}",
        "regions", "triplets", "plan_1t", "plan_all", "us/triplet", "clarabel_1t", "speedup"
    );
    for &sides in POLYGON_REGIONS {
        let m =
            ["plan_1t", "plan_all", "clarabel_1t"].map(|s| median_ms("polygons", &format!("{s}/{sides}")));
        let n = triplet_count(sides);
        let speedup = match (m[2], m[0]) {
            (Some(a), Some(b)) if b > 0.0 => format!("{:.1}", a / b),
            _ => "-".into(),
        };
        println!(
            "{:<8} {:>9} {:>9} {:>9} {:>11} {:>12} {:>8}",
            sides,
            n,
            cell(m[0]),
            cell(m[1]),
            m[0].map_or("-".into(), |v| format!("{:.2}", v * 1e3 / n as f64)),
            cell(m[2]),
            speedup
        );
    }
}
