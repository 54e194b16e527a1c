//! The polygon stage's tests: known shapes (rectangles at every rotation, a triangle, an L, a disc), degenerate inputs, and properties of fits of random shapes and masks.

use super::*;
use crate::contour::trace_outer_boundary;
use crate::geometry::{distance_to_segment, point_in_polygon, signed_area_displayed};
use crate::mask::Mask;
use crate::test_shapes::{self, ShapePose};
use proptest::prelude::*;
use std::f64::consts::PI;

/// The service's default tolerance and merge angle.
const TOLERANCE_PX: f64 = 2.0;

fn merge_angle_rad() -> f64 {
    5f64.to_radians()
}

struct Fitted {
    mask: Mask,
    contour: Contour,
    polygon: Polygon,
}

/// `shape` (image coordinates) rasterised with a 4 px margin, traced and approximated.
fn fit_shape(shape: &[Point2], tolerance_px: f64, merge_angle_rad: f64) -> Fitted {
    let raster = test_shapes::rasterize_with_margin(shape, 4);
    fit_mask(raster.mask, tolerance_px, merge_angle_rad)
}

fn fit_mask(mask: Mask, tolerance_px: f64, merge_angle_rad: f64) -> Fitted {
    let contour = trace_outer_boundary(&mask).unwrap_or(Contour { points: Vec::new() });
    let polygon = approximate(&contour, tolerance_px, merge_angle_rad);
    Fitted {
        mask,
        contour,
        polygon,
    }
}

/// Rasterise `shape` exactly where it is (no shift) into a `width` x `height` image.
fn fit_in_place(shape: &[Point2], width: u32, height: u32) -> Fitted {
    fit_mask(
        test_shapes::rasterize(shape, width, height),
        TOLERANCE_PX,
        merge_angle_rad(),
    )
}

fn distance_to_boundary(p: Point2, polygon: &Polygon) -> f64 {
    polygon
        .segments
        .iter()
        .map(|s| distance_to_segment(p, s.start, s.end))
        .fold(f64::INFINITY, f64::min)
}

/// Match the polygon to the `truth` polygon (same vertex count, same orientation) starting at
/// the vertex nearest truth[0]; return the largest vertex distance and side-length error, px.
fn deviation_from(polygon: &Polygon, truth: &[Point2]) -> (f64, f64) {
    let m = truth.len();
    assert_eq!(polygon.vertices.len(), m, "vertices {:?}", polygon.vertices);
    let offset = (0..m)
        .min_by(|&a, &b| {
            polygon.vertices[a]
                .distance(truth[0])
                .total_cmp(&polygon.vertices[b].distance(truth[0]))
        })
        .unwrap_or(0);
    let mut worst_vertex = 0.0f64;
    let mut worst_length = 0.0f64;
    for i in 0..m {
        let v = polygon.vertices[(i + offset) % m];
        worst_vertex = worst_vertex.max(v.distance(truth[i]));
        let true_length = truth[i].distance(truth[(i + 1) % m]);
        worst_length = worst_length.max((polygon.segments[(i + offset) % m].length_px - true_length).abs());
    }
    (worst_vertex, worst_length)
}

/// Structural invariants every non-empty result must satisfy, whatever the input.
fn check_structure(points: &[Point2], polygon: &Polygon) -> Result<(), TestCaseError> {
    let m = polygon.segments.len();
    let n = points.len();
    prop_assert!(m >= 3, "{m} segments");
    prop_assert_eq!(polygon.vertices.len(), m);
    prop_assert_eq!(polygon.reflex.len(), m);
    prop_assert!(
        signed_area_displayed(&polygon.vertices) > 0.0,
        "not counter-clockwise as displayed"
    );
    let moments = PrefixMoments::new(points);
    let mut covered = 0;
    for (i, s) in polygon.segments.iter().enumerate() {
        let next = &polygon.segments[(i + 1) % m];
        prop_assert!(s.start.is_finite() && s.end.is_finite());
        prop_assert_eq!(s.start, polygon.vertices[i]);
        prop_assert_eq!(s.end, polygon.vertices[(i + 1) % m]);
        prop_assert!(s.length_px > 0.0);
        // Float tolerances: 1e-9 relative to the quantities compared.
        prop_assert!((s.length_px - s.start.distance(s.end)).abs() <= 1e-9 * (1.0 + s.length_px));
        let tangent = (s.end - s.start) / s.length_px;
        prop_assert!((s.inward_normal.norm() - 1.0).abs() < 1e-9);
        prop_assert!(s.inward_normal.distance(tangent.inward_normal_of_ccw_tangent()) < 1e-9);
        // The runs tile the contour, sharing their end points.
        prop_assert!(s.point_count >= 2 && s.first_point < n);
        prop_assert_eq!(next.first_point, (s.first_point + s.point_count - 1) % n);
        covered += s.point_count - 1;
        // fit_rms_px and the direction refer to this run's own least-squares line.
        let line = moments.fit(points, s.first_point, s.point_count);
        prop_assert!((line.rms_px - s.fit_rms_px).abs() <= 1e-9 * (1.0 + s.fit_rms_px));
        prop_assert!(
            tangent.dot(line.direction) > 0.0,
            "segment {} runs against its fit",
            i
        );
        // Reflex iff the boundary turns clockwise as displayed at the vertex, from the angle
        // between the incoming and outgoing sides (raw y-down coordinates: positive turn).
        let incoming = s.start - polygon.vertices[(i + m - 1) % m];
        let turn = incoming.cross(tangent).atan2(incoming.dot(tangent));
        prop_assert_eq!(polygon.reflex[i], turn > 0.0, "vertex {} turns by {}", i, turn);
    }
    prop_assert_eq!(covered, n, "the runs cover the contour exactly once");
    Ok(())
}

/// The contour as traced: closed, unit steps, counter-clockwise as displayed.
fn check_contour(contour: &Contour) -> Result<(), TestCaseError> {
    let n = contour.len();
    prop_assert!(n >= 4);
    for i in 0..n {
        let step = contour.points[(i + 1) % n] - contour.points[i];
        prop_assert_eq!(step.x.abs() + step.y.abs(), 1.0, "step {} is {:?}", i, step);
    }
    prop_assert!(signed_area_displayed(&contour.points) > 0.0);
    Ok(())
}

/// Inward normals point into the polygon (just inside every segment's midpoint) and, where the
/// object is thick enough to tell, into the object's pixels.
fn check_normals(fitted: &Fitted, depth_px: f64) -> Result<(), TestCaseError> {
    let polygon = &fitted.polygon;
    for (i, s) in polygon.segments.iter().enumerate() {
        let mid = (s.start + s.end) * 0.5;
        let just_inside = mid + s.inward_normal * 1e-6;
        let just_outside = mid - s.inward_normal * 1e-6;
        prop_assert!(point_in_polygon(just_inside, &polygon.vertices), "segment {}", i);
        prop_assert!(
            !point_in_polygon(just_outside, &polygon.vertices),
            "segment {}",
            i
        );
        // A point `depth_px` inside, at least that far from every side, is farther inside
        // than any contour point strays from the polygon: it must lie on an object pixel.
        let deep = mid + s.inward_normal * depth_px;
        if distance_to_boundary(deep, polygon) >= depth_px - 1e-9 && point_in_polygon(deep, &polygon.vertices)
        {
            prop_assert!(
                fitted.mask.get(deep.x.floor() as i64, deep.y.floor() as i64),
                "segment {}: {:?} is background",
                i,
                deep
            );
        }
    }
    Ok(())
}

fn contour_is_self_avoiding(contour: &Contour) -> bool {
    let mut corners: Vec<(i64, i64)> = contour.points.iter().map(|p| (p.x as i64, p.y as i64)).collect();
    corners.sort_unstable();
    corners.dedup();
    corners.len() == contour.len()
}

#[test]
fn an_axis_aligned_100_by_80_rectangle_has_four_convex_corners_and_exact_sides() {
    let truth = ShapePose {
        scale: 1.0,
        rotation_rad: 0.0,
        offset: Vec2::new(70.0, 60.0),
    }
    .place(&test_shapes::rectangle(100.0, 80.0));
    let fitted = fit_in_place(&truth, 140, 120);
    let polygon = &fitted.polygon;
    assert_eq!(polygon.segments.len(), 4);
    assert!(polygon.reflex.iter().all(|&r| !r));
    let (vertex_px, length_px) = deviation_from(polygon, &truth);
    // Pixel-aligned sides are fitted exactly (tolerance 1e-9 px).
    assert!(vertex_px < 1e-9 && length_px < 1e-9, "{vertex_px} {length_px}");
    check_structure(&fitted.contour.points, polygon).unwrap();
    for s in &polygon.segments {
        assert!(s.fit_rms_px < 1e-9);
    }
}

#[test]
fn a_rectangle_rotated_30_degrees_keeps_four_sides_within_one_and_a_half_pixels() {
    let truth = ShapePose {
        scale: 1.0,
        rotation_rad: 30f64.to_radians(),
        offset: Vec2::new(80.3, 75.6),
    }
    .place(&test_shapes::rectangle(100.0, 80.0));
    let fitted = fit_in_place(&truth, 160, 150);
    let polygon = &fitted.polygon;
    assert_eq!(polygon.segments.len(), 4, "{:?}", polygon.vertices);
    assert!(polygon.reflex.iter().all(|&r| !r));
    let (vertex_px, length_px) = deviation_from(polygon, &truth);
    assert!(length_px <= 1.5, "side length off by {length_px} px");
    assert!(vertex_px <= 1.5, "corner off by {vertex_px} px");
    check_structure(&fitted.contour.points, polygon).unwrap();
}

#[test]
fn rectangles_at_every_rotation_and_phase_keep_four_sides_and_their_corners() {
    for step in 0..24 {
        let angle_deg = 7.5 * step as f64 + 1.3;
        let truth = ShapePose {
            scale: 1.0,
            rotation_rad: angle_deg.to_radians(),
            offset: Vec2::new(80.0 + 0.17 * step as f64, 80.0 + 0.41 * (step % 5) as f64),
        }
        .place(&test_shapes::rectangle(100.0, 60.0));
        let fitted = fit_in_place(&truth, 160, 160);
        let polygon = &fitted.polygon;
        assert_eq!(
            polygon.segments.len(),
            4,
            "at {angle_deg} deg: {:?}",
            polygon.vertices
        );
        let (vertex_px, length_px) = deviation_from(polygon, &truth);
        assert!(
            length_px <= 1.5,
            "at {angle_deg} deg: side length off by {length_px} px"
        );
        assert!(
            vertex_px <= 1.5,
            "at {angle_deg} deg: corner off by {vertex_px} px"
        );
    }
}

#[test]
fn a_triangle_keeps_three_sides_and_its_corners() {
    let truth = test_shapes::triangle(
        Vec2::new(20.3, 15.7),
        Vec2::new(150.2, 42.9),
        Vec2::new(61.8, 131.4),
    );
    let fitted = fit_in_place(&truth, 170, 150);
    let polygon = &fitted.polygon;
    assert_eq!(polygon.segments.len(), 3, "{:?}", polygon.vertices);
    assert!(polygon.reflex.iter().all(|&r| !r));
    let (vertex_px, length_px) = deviation_from(polygon, &truth);
    assert!(length_px <= 1.5, "side length off by {length_px} px");
    assert!(vertex_px <= 1.5, "corner off by {vertex_px} px");
    check_structure(&fitted.contour.points, polygon).unwrap();
}

#[test]
fn an_l_shape_has_exactly_one_reflex_vertex_at_its_inner_corner() {
    for angle_deg in [0.0, 20.0, 135.0] {
        let truth = ShapePose {
            scale: 1.0,
            rotation_rad: f64::to_radians(angle_deg),
            offset: Vec2::new(100.4, 100.7),
        }
        .place(&test_shapes::l_shape(120.0, 100.0, 40.0));
        let fitted = fit_in_place(&truth, 200, 200);
        let polygon = &fitted.polygon;
        assert_eq!(
            polygon.segments.len(),
            6,
            "at {angle_deg} deg: {:?}",
            polygon.vertices
        );
        let reflex: Vec<usize> = (0..6).filter(|&i| polygon.reflex[i]).collect();
        assert_eq!(reflex.len(), 1, "at {angle_deg} deg: {:?}", polygon.reflex);
        // Index 4 of the model shape is its inner corner (tolerance 1.5 px).
        let inner = polygon.vertices[reflex[0]];
        assert!(
            inner.distance(truth[4]) <= 1.5,
            "at {angle_deg} deg: {inner:?} vs {:?}",
            truth[4]
        );
        let (vertex_px, length_px) = deviation_from(polygon, &truth);
        assert!(
            vertex_px <= 1.5 && length_px <= 1.5,
            "at {angle_deg} deg: {vertex_px} {length_px}"
        );
        check_structure(&fitted.contour.points, polygon).unwrap();
    }
}

#[test]
fn a_disc_of_radius_60_is_fitted_by_sides_whose_rms_is_within_the_tolerance() {
    let centre = Vec2::new(70.4, 70.3);
    let mask = test_shapes::disc(centre, 60.0, 141, 141);
    let fitted = fit_mask(mask, TOLERANCE_PX, merge_angle_rad());
    let polygon = &fitted.polygon;
    check_structure(&fitted.contour.points, polygon).unwrap();
    // A chord whose sagitta is the tolerance spans 2 sqrt(2 r e) = 31 px of a 377 px circle.
    assert!(polygon.segments.len() >= 8, "{} segments", polygon.segments.len());
    assert!(polygon.reflex.iter().all(|&r| !r));
    for s in &polygon.segments {
        assert!(s.fit_rms_px <= TOLERANCE_PX, "rms {}", s.fit_rms_px);
        assert!(s.fit_rms_px > 0.0, "a curved run has a residual");
    }
    // Vertices sit near the circle: outside by at most a few tolerances, inside by at most one
    // plus the pixel quantisation (1 px).
    for v in &polygon.vertices {
        let r = v.distance(centre);
        assert!(
            r > 60.0 - TOLERANCE_PX - 1.0 && r < 60.0 + 3.0 * TOLERANCE_PX,
            "vertex at radius {r}"
        );
    }
    for &p in &fitted.contour.points {
        assert!(distance_to_boundary(p, polygon) <= TOLERANCE_PX, "{p:?}");
    }
}

#[test]
fn degenerate_inputs_never_panic_and_give_empty_or_well_formed_polygons() {
    let shapes = [
        Mask::from_fn(3, 3, |x, y| (x, y) == (1, 1)),
        Mask::from_fn(4, 4, |x, y| (x, y) == (1, 1) || (x, y) == (2, 2)),
        Mask::from_fn(3, 14, |x, y| x == 1 && (1..13).contains(&y)),
        Mask::from_fn(14, 3, |x, y| y == 1 && (1..13).contains(&x)),
        Mask::from_fn(12, 12, |x, y| x == y),
        Mask::from_fn(5, 5, |x, y| (x + y) % 2 == 0),
        Mask::from_fn(2, 2, |_, _| true),
    ];
    for mask in shapes {
        for tolerance_px in [0.0, 0.1, 0.5, 2.0, 1000.0, f64::NAN, -1.0, f64::INFINITY] {
            for merge_angle_rad in [0.0, 0.1, PI, f64::NAN, -1.0] {
                let fitted = fit_mask(mask.clone(), tolerance_px, merge_angle_rad);
                if !fitted.polygon.segments.is_empty() {
                    check_structure(&fitted.contour.points, &fitted.polygon).unwrap();
                }
            }
        }
    }
    let odd_contours = [
        vec![],
        vec![Vec2::new(1.0, 1.0)],
        vec![Vec2::new(1.0, 1.0), Vec2::new(2.0, 1.0)],
        vec![Vec2::new(1.0, 1.0); 7],
        vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(2.0, 0.0),
            Vec2::new(1.0, 0.0),
        ],
        vec![Vec2::new(0.0, 0.0), Vec2::new(f64::NAN, 1.0), Vec2::new(1.0, 1.0)],
        vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(f64::INFINITY, 1.0),
            Vec2::new(1.0, 1.0),
        ],
        vec![
            Vec2::new(1e300, 0.0),
            Vec2::new(-1e300, 1e300),
            Vec2::new(1.0, -1e300),
        ],
    ];
    for points in odd_contours {
        let polygon = approximate(
            &Contour {
                points: points.clone(),
            },
            TOLERANCE_PX,
            merge_angle_rad(),
        );
        if !polygon.segments.is_empty() {
            check_structure(&points, &polygon).unwrap();
        }
    }
}

#[test]
fn a_single_pixel_and_a_one_pixel_line_still_make_polygons() {
    let pixel = fit_mask(
        Mask::from_fn(3, 3, |x, y| (x, y) == (1, 1)),
        TOLERANCE_PX,
        merge_angle_rad(),
    );
    check_structure(&pixel.contour.points, &pixel.polygon).unwrap();
    let line = fit_mask(
        Mask::from_fn(3, 22, |x, y| x == 1 && (1..21).contains(&y)),
        TOLERANCE_PX,
        merge_angle_rad(),
    );
    check_structure(&line.contour.points, &line.polygon).unwrap();
    // Its two long sides survive as sides of about its length (tolerance 2 px).
    let long = line
        .polygon
        .segments
        .iter()
        .filter(|s| s.length_px > 18.0)
        .count();
    assert!(long >= 2, "{:?}", line.polygon.segments);
}

#[test]
fn every_object_of_a_four_by_four_mask_makes_a_polygon() {
    // All 65,535 non-empty 4 x 4 masks: slivers, diagonal chains, C shapes, single pixels.
    for bits in 1u32..(1 << 16) {
        let mask = Mask::from_fn(4, 4, |x, y| bits & (1 << (4 * y + x)) != 0);
        for tolerance_px in [0.5, 2.0] {
            let fitted = fit_mask(mask.clone(), tolerance_px, merge_angle_rad());
            check_structure(&fitted.contour.points, &fitted.polygon)
                .unwrap_or_else(|e| panic!("mask {bits:#06x} at {tolerance_px} px: {e}"));
        }
    }
}

#[test]
fn another_start_point_gives_the_same_polygon_when_no_distances_tie() {
    // The same outline read from another start point gives the same polygon up to the
    // starting vertex (the split starts from the far-apart pair, not from index 0).
    let truth = ShapePose {
        scale: 1.0,
        rotation_rad: 0.4,
        offset: Vec2::new(70.2, 60.9),
    }
    .place(&test_shapes::l_shape(90.0, 70.0, 30.0));
    let fitted = fit_in_place(&truth, 150, 130);
    let n = fitted.contour.len();
    let mut rotated = fitted.contour.points.clone();
    rotated.rotate_left(n / 3);
    let again = approximate(&Contour { points: rotated }, TOLERANCE_PX, merge_angle_rad());
    let m = fitted.polygon.vertices.len();
    assert_eq!(again.vertices.len(), m);
    for v in &again.vertices {
        let nearest = fitted
            .polygon
            .vertices
            .iter()
            .map(|w| w.distance(*v))
            .fold(f64::INFINITY, f64::min);
        assert!(nearest < 1e-6, "{v:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(192))]

    /// At typical tolerances (the default is 2 px) every contour point is within the tolerance
    /// of its run's least-squares line, and within 1.25 tolerances of the polygon: the extra
    /// quarter covers corner cutting (a point shared by two runs, within the tolerance of both
    /// lines, can sit beyond both segment ends at a sharp corner) and segment ends placed by a
    /// fallback vertex; none was needed over 20,000 random cases.
    #[test]
    fn random_shapes_at_typical_tolerances_are_fitted_within_the_tolerance(
        shape in test_shapes::arb_placed_shape(10.0..=200.0),
        tolerance_px in 1.0..=3.0f64,
        merge_angle_deg in 0.0..=15.0f64,
    ) {
        let fitted = fit_shape(&shape, tolerance_px, merge_angle_deg.to_radians());
        check_contour(&fitted.contour)?;
        let polygon = &fitted.polygon;
        check_structure(&fitted.contour.points, polygon)?;
        let points = &fitted.contour.points;
        let moments = PrefixMoments::new(points);
        let n = points.len();
        for s in &polygon.segments {
            let line = moments.fit(points, s.first_point, s.point_count);
            for k in 0..s.point_count {
                let p = points[(s.first_point + k) % n];
                prop_assert!(line.distance(p) <= tolerance_px + 1e-9, "{:?} is {} from its line", p, line.distance(p));
            }
        }
        for &p in points {
            let d = distance_to_boundary(p, polygon);
            prop_assert!(d <= 1.25 * tolerance_px, "{:?} is {} px from the polygon", p, d);
        }
        check_normals(&fitted, 2.0 * tolerance_px + 0.5)?;
        if contour_is_self_avoiding(&fitted.contour) {
            prop_assert!(test_shapes::is_simple(&polygon.vertices), "{:?}", polygon.vertices);
        }
        // The area between contour and polygon is a band along the n unit steps of the
        // contour, on average no wider than half the tolerance (observed: under 0.25).
        let area_error = (signed_area_displayed(&polygon.vertices) - signed_area_displayed(points)).abs();
        prop_assert!(area_error <= 0.5 * tolerance_px * n as f64, "area off by {}", area_error);
    }

    /// At any tolerance, including those at the pixel scale where the staircase itself decides
    /// the runs, every point is within twice the tolerance of the polygon (a fallback vertex
    /// is at most one tolerance off either line), and beyond one tolerance only near vertices:
    /// at most 5 % of the points (observed: under 4 %).
    #[test]
    fn random_shapes_at_any_tolerance_stay_within_twice_the_tolerance(
        shape in test_shapes::arb_placed_shape(10.0..=200.0),
        tolerance_px in 0.5..=10.0f64,
        merge_angle_deg in 0.0..=15.0f64,
    ) {
        let fitted = fit_shape(&shape, tolerance_px, merge_angle_deg.to_radians());
        let polygon = &fitted.polygon;
        check_structure(&fitted.contour.points, polygon)?;
        let points = &fitted.contour.points;
        let mut beyond = 0;
        for &p in points {
            let d = distance_to_boundary(p, polygon);
            prop_assert!(d <= 2.0 * tolerance_px, "{:?} is {} px from the polygon", p, d);
            beyond += usize::from(d > tolerance_px);
        }
        prop_assert!(beyond as f64 <= 0.05 * points.len() as f64, "{} of {} beyond", beyond, points.len());
        check_normals(&fitted, 2.0 * tolerance_px + 0.5)?;
    }

    #[test]
    fn tiny_shapes_never_panic_and_give_empty_or_well_formed_polygons(
        shape in test_shapes::arb_placed_shape(0.3..=8.0),
        tolerance_px in 0.1..=5.0f64,
    ) {
        let fitted = fit_shape(&shape, tolerance_px, merge_angle_rad());
        if !fitted.contour.is_empty() {
            check_contour(&fitted.contour)?;
        }
        if !fitted.polygon.segments.is_empty() {
            check_structure(&fitted.contour.points, &fitted.polygon)?;
        }
    }

    #[test]
    fn random_small_masks_never_panic_and_give_empty_or_well_formed_polygons(
        width in 1u32..=9,
        height in 1u32..=9,
        bits in proptest::collection::vec(any::<bool>(), 81),
        tolerance_px in 0.1..=3.0f64,
    ) {
        let mask = Mask::from_fn(width, height, |x, y| bits[(y * 9 + x) as usize]);
        let fitted = fit_mask(mask, tolerance_px, merge_angle_rad());
        if !fitted.contour.is_empty() {
            check_contour(&fitted.contour)?;
            // Every traced object has an area of at least one pixel, so a polygon exists.
            prop_assert!(fitted.polygon.segments.len() >= 3, "no polygon for {:?}", fitted.contour.points);
            check_structure(&fitted.contour.points, &fitted.polygon)?;
        }
    }

    #[test]
    fn arbitrary_point_lists_never_panic(
        points in proptest::collection::vec((-50.0..50.0f64, -50.0..50.0f64), 0..40),
        tolerance_px in 0.0..=5.0f64,
    ) {
        let points: Vec<Point2> = points.into_iter().map(|(x, y)| Vec2::new(x, y)).collect();
        let polygon = approximate(&Contour { points: points.clone() }, tolerance_px, merge_angle_rad());
        if !polygon.segments.is_empty() {
            check_structure(&points, &polygon)?;
        }
    }
}
