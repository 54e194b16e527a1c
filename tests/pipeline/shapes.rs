//! Known answers on drawn shapes, planned from PNG bytes through the public entry point.

use crate::helpers::{draw_polygon, p, plan_png};
use graspd::database::SceneObject;
use graspd::geometry::Point2;

fn sorted_lengths(db: &SceneObject) -> Vec<f64> {
    let mut v: Vec<f64> = db.segments.iter().map(|s| s.item.length_px).collect();
    v.sort_by(f64::total_cmp);
    v
}

fn assert_lengths_within(db: &SceneObject, expected: &[f64], tolerance_px: f64) {
    let got = sorted_lengths(db);
    assert_eq!(got.len(), expected.len(), "segment lengths {got:?}");
    for (g, e) in got.iter().zip(expected) {
        assert!(
            (g - e).abs() <= tolerance_px,
            "length {g} vs {e} (tolerance {tolerance_px}); all {got:?}"
        );
    }
}

fn rotated_rectangle(centre: Point2, half_w: f64, half_h: f64, angle_rad: f64) -> Vec<Point2> {
    let (s, c) = angle_rad.sin_cos();
    [
        (-half_w, -half_h),
        (half_w, -half_h),
        (half_w, half_h),
        (-half_w, half_h),
    ]
    .iter()
    .map(|&(x, y)| p(centre.x + c * x - s * y, centre.y + s * x + c * y))
    .collect()
}

#[test]
fn an_axis_aligned_100_by_80_rectangle_gives_four_convex_segments_of_its_side_lengths() {
    let image = draw_polygon(
        200,
        160,
        &[p(50.0, 40.0), p(150.0, 40.0), p(150.0, 120.0), p(50.0, 120.0)],
    );
    let db = plan_png(&image, &[]);
    assert_lengths_within(&db, &[80.0, 80.0, 100.0, 100.0], 1.5);
    assert!(db.contour.reflex.iter().all(|&r| !r), "all corners convex");
    let object = &db;
    assert!(
        object.features.centroid.distance(p(100.0, 80.0)) <= 0.5,
        "{:?}",
        object.features.centroid
    );
    assert_eq!(object.features.bbox, [50, 40, 150, 120]);
    // Each side keeps a region with a margin of fr = 6 at both (convex) ends (tolerance 1.5 px).
    assert_eq!(db.regions.len(), 4);
    for r in &db.regions {
        let side = db.segments[r.item.segment].item.length_px;
        assert!(
            (r.item.length_px - (side - 12.0)).abs() <= 1.5,
            "region {} on side {}",
            r.item.length_px,
            side
        );
    }
}

#[test]
fn a_rectangle_rotated_by_thirty_degrees_keeps_four_sides_and_its_centre() {
    let vertices = rotated_rectangle(p(150.0, 150.0), 50.0, 40.0, 30f64.to_radians());
    let db = plan_png(&draw_polygon(300, 300, &vertices), &[]);
    assert_lengths_within(&db, &[80.0, 80.0, 100.0, 100.0], 1.5);
    assert!(db.contour.reflex.iter().all(|&r| !r));
    let centroid = db.features.centroid;
    assert!(centroid.distance(p(150.0, 150.0)) <= 0.5, "{centroid:?}");
    let orientation = db.features.orientation_rad;
    assert!(
        (orientation - 30f64.to_radians()).abs() < 0.02,
        "main axis {orientation} rad (tolerance 0.02)"
    );
    for v in &vertices {
        let nearest = db
            .contour
            .vertices
            .iter()
            .map(|w| w.distance(*v))
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest <= 1.5,
            "corner {v:?} is {nearest} px from the nearest vertex"
        );
    }
}

#[test]
fn a_triangle_gives_three_segments_of_its_side_lengths() {
    let vertices = [p(40.0, 200.0), p(200.0, 200.0), p(120.0, 60.0)];
    let db = plan_png(&draw_polygon(240, 240, &vertices), &[]);
    let slant = (80.0f64 * 80.0 + 140.0 * 140.0).sqrt();
    assert_lengths_within(&db, &[160.0, slant, slant], 1.5);
    assert!(db.contour.reflex.iter().all(|&r| !r));
    let centroid = db.features.centroid;
    assert!(centroid.distance(p(120.0, 460.0 / 3.0)) <= 0.5, "{centroid:?}");
}

/// The end of a region on `segment` closest to `corner`, as a distance from the corner.
fn margin_at(db: &SceneObject, segment: usize, corner: Point2) -> f64 {
    db.regions
        .iter()
        .filter(|r| r.item.segment == segment)
        .flat_map(|r| [r.item.start.distance(corner), r.item.end.distance(corner)])
        .fold(f64::INFINITY, f64::min)
}

/// Segments with an end vertex within 1.5 px of `corner`.
fn segments_at(db: &SceneObject, corner: Point2) -> Vec<usize> {
    db.segments
        .iter()
        .filter(|s| s.item.start.distance(corner) <= 1.5 || s.item.end.distance(corner) <= 1.5)
        .map(|s| s.id)
        .collect()
}

#[test]
fn an_l_shape_has_one_reflex_vertex_and_a_margin_of_fr_beside_it() {
    let vertices = [
        p(40.0, 40.0),
        p(200.0, 40.0),
        p(200.0, 100.0),
        p(100.0, 100.0),
        p(100.0, 200.0),
        p(40.0, 200.0),
    ];
    let db = plan_png(&draw_polygon(240, 240, &vertices), &[("finger_radius_px", "10")]);
    let reflex: Vec<Point2> = db
        .contour
        .vertices
        .iter()
        .zip(&db.contour.reflex)
        .filter(|(_, r)| **r)
        .map(|(v, _)| *v)
        .collect();
    assert_eq!(reflex.len(), 1, "reflex vertices {reflex:?}");
    assert!(reflex[0].distance(p(100.0, 100.0)) <= 1.5, "{:?}", reflex[0]);
    // Free-space opening 90 degrees: margin max(fr, fr cot 45deg) = fr = 10 (tolerance 1.5 px).
    let beside = segments_at(&db, reflex[0]);
    assert_eq!(beside.len(), 2);
    for s in beside {
        let margin = margin_at(&db, s, reflex[0]);
        assert!((margin - 10.0).abs() <= 1.5, "margin {margin} on segment {s}");
    }
}

#[test]
fn a_sixty_degree_notch_keeps_fingers_fr_cot_thirty_degrees_from_its_apex() {
    let half_mouth = 80.0 * 30f64.to_radians().tan();
    let vertices = [
        p(40.0, 100.0),
        p(150.0 - half_mouth, 100.0),
        p(150.0, 180.0),
        p(150.0 + half_mouth, 100.0),
        p(260.0, 100.0),
        p(260.0, 220.0),
        p(40.0, 220.0),
    ];
    let db = plan_png(&draw_polygon(300, 260, &vertices), &[("finger_radius_px", "10")]);
    let apex = p(150.0, 180.0);
    let walls = segments_at(&db, apex);
    assert_eq!(walls.len(), 2, "two walls meet at the apex");
    for s in walls {
        let margin = margin_at(&db, s, apex);
        // 10 cot(30 deg) = 17.321; the apex itself is located to about a pixel (tolerance 1.5 px).
        assert!((margin - 17.320508).abs() <= 1.5, "margin {margin} on wall {s}");
    }
}

/// A 220 x 140 block with a slot of the given width and depth 60 cut down from the top.
fn slotted_block(slot_width: f64) -> Vec<Point2> {
    let (x0, x1) = (150.0 - slot_width / 2.0, 150.0 + slot_width / 2.0);
    vec![
        p(40.0, 60.0),
        p(x0, 60.0),
        p(x0, 120.0),
        p(x1, 120.0),
        p(x1, 60.0),
        p(260.0, 60.0),
        p(260.0, 200.0),
        p(40.0, 200.0),
    ]
}

fn regions_inside_slot(db: &SceneObject, slot_width: f64) -> Vec<f64> {
    let half = slot_width / 2.0 + 1.0;
    db.regions
        .iter()
        .filter(|r| {
            let mid = (r.item.start + r.item.end) * 0.5;
            (mid.x - 150.0).abs() <= half && mid.y > 62.0 && mid.y <= 122.0
        })
        .map(|r| r.item.length_px)
        .collect()
}

#[test]
fn a_slot_narrower_than_two_finger_radii_has_no_region_inside() {
    let db = plan_png(
        &draw_polygon(300, 240, &slotted_block(8.0)),
        &[("finger_radius_px", "6")],
    );
    assert_eq!(regions_inside_slot(&db, 8.0), Vec::<f64>::new());
    assert!(!db.excluded_segments.is_empty());
}

#[test]
fn a_slot_wider_than_two_finger_radii_keeps_regions_on_its_walls_and_bottom() {
    let db = plan_png(
        &draw_polygon(300, 240, &slotted_block(20.0)),
        &[("finger_radius_px", "6")],
    );
    let inside = regions_inside_slot(&db, 20.0);
    assert!(inside.len() >= 3, "walls and bottom: {inside:?}");
    // The bottom (20 px between two reflex corners) keeps 20 - 2 fr = 8 px (tolerance 1.5 px).
    assert!(inside.iter().any(|l| (l - 8.0).abs() <= 1.5), "{inside:?}");
}

#[test]
fn a_disc_gives_segments_that_each_fit_within_the_tolerance() {
    let vertices: Vec<Point2> = (0..720)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 720.0;
            p(100.0 + 60.0 * a.cos(), 100.0 + 60.0 * a.sin())
        })
        .collect();
    let db = plan_png(&draw_polygon(200, 200, &vertices), &[]);
    assert!(db.segments.len() >= 8, "{} segments", db.segments.len());
    for s in &db.segments {
        assert!(
            s.item.fit_rms_px <= 2.0,
            "segment {} rms {}",
            s.id,
            s.item.fit_rms_px
        );
    }
    for v in &db.contour.vertices {
        let r = v.distance(p(100.0, 100.0));
        assert!((r - 60.0).abs() <= 2.5, "vertex at radius {r} (tolerance 2.5 px)");
    }
}

#[test]
fn the_same_image_and_parameters_give_the_same_bytes_apart_from_timings() {
    let image = draw_polygon(120, 100, &[p(20.0, 20.0), p(90.0, 30.0), p(70.0, 80.0)]);
    let plan = || {
        let params = graspd::params::PlanParams::default();
        let bytes = crate::helpers::png_bytes(&image);
        graspd::pipeline::plan_bytes(&bytes, None, &params, &Default::default())
            .expect("plans")
            .database
    };
    let (mut a, mut b) = (plan(), plan());
    a.timings_ms = Default::default();
    b.timings_ms = Default::default();
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
}
