//! Property tests of the whole pipeline on random polygons drawn at random scales and rotations.
//!
//! Checked against the drawn pixels themselves, not against the pipeline's own intermediate data:
//! the boundary pixels lie near the fitted polygon, inward normals point into the object, and a
//! fingertip disc placed at any grasping-region point holds no object pixel.

use crate::helpers::{draw_polygon, p, plan_png};
use graspd::geometry::{Point2, distance_to_segment, point_in_polygon, signed_area_displayed};
use graspd::params::PlanParams;
use image::GrayImage;
use proptest::prelude::*;

/// A star-shaped polygon: `radii` at equal angle steps, scaled, rotated and centred in the image.
fn star(radii: &[f64], scale: f64, rotation_rad: f64, centre: Point2) -> Vec<Point2> {
    let k = radii.len() as f64;
    radii
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let a = rotation_rad + i as f64 * std::f64::consts::TAU / k;
            p(centre.x + scale * r * a.cos(), centre.y + scale * r * a.sin())
        })
        .collect()
}

fn is_object(image: &GrayImage, x: i64, y: i64) -> bool {
    x >= 0
        && y >= 0
        && x < image.width() as i64
        && y < image.height() as i64
        && image.get_pixel(x as u32, y as u32).0[0] > 127
}

fn distance_to_polygon(q: Point2, vertices: &[Point2]) -> f64 {
    (0..vertices.len())
        .map(|i| distance_to_segment(q, vertices[i], vertices[(i + 1) % vertices.len()]))
        .fold(f64::INFINITY, f64::min)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, .. ProptestConfig::default() })]

    #[test]
    fn random_polygons_plan_into_polygons_that_follow_the_drawn_boundary(
        radii in prop::collection::vec(0.45f64..1.0, 5..11),
        scale in 40.0f64..110.0,
        rotation in 0.0f64..std::f64::consts::TAU,
        finger_radius in 2.0f64..9.0,
    ) {
        let size = (2.0 * scale + 30.0).ceil() as u32;
        let centre = p(size as f64 / 2.0 + 0.3, size as f64 / 2.0 - 0.2);
        let drawn = star(&radii, scale, rotation, centre);
        let image = draw_polygon(size, size, &drawn);
        let fr = format!("{finger_radius}");
        let db = plan_png(&image, &[("finger_radius_px", &fr)]);
        let vertices = &db.contour.vertices;
        prop_assert!(vertices.len() >= 3);
        prop_assert!(signed_area_displayed(vertices) > 0.0, "counter-clockwise as displayed");

        // Every boundary crack (between an object pixel and a background 4-neighbour) has its
        // midpoint within the fit tolerance of the polygon, plus 1 px for the blur's rounding of
        // sharp corners before thresholding.
        let tolerance = PlanParams::default().fit_tolerance_px + 1.0;
        for y in 0..size as i64 {
            for x in 0..size as i64 {
                if !is_object(&image, x, y) { continue; }
                for (dx, dy) in [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)] {
                    if is_object(&image, x + dx, y + dy) { continue; }
                    let crack = p(x as f64 + 0.5 + 0.5 * dx as f64, y as f64 + 0.5 + 0.5 * dy as f64);
                    let d = distance_to_polygon(crack, vertices);
                    prop_assert!(d <= tolerance, "crack {crack:?} is {d} px from the polygon");
                }
            }
        }

        // Inward normals point into the object: 2 px inside each long segment's midpoint is object.
        for s in db.segments.iter().filter(|s| s.item.length_px >= 8.0) {
            let inside = (s.item.start + s.item.end) * 0.5 + s.item.inward_normal * 3.0;
            prop_assert!(point_in_polygon(inside, &drawn), "segment {} normal points out", s.id);
        }

        // A fingertip disc at any region point holds no object pixel centre (it may graze the
        // boundary by the fit tolerance plus 1 px, as above).
        let slack = tolerance;
        for r in &db.regions {
            for k in 0..=8 {
                let c = r.item.start + (r.item.end - r.item.start) * (k as f64 / 8.0);
                let q = c - r.item.inward_normal * finger_radius;
                let reach = (finger_radius - slack).max(0.0);
                let (x0, x1) = ((q.x - reach).floor() as i64, (q.x + reach).ceil() as i64);
                let (y0, y1) = ((q.y - reach).floor() as i64, (q.y + reach).ceil() as i64);
                for y in y0..=y1 {
                    for x in x0..=x1 {
                        let centre = p(x as f64 + 0.5, y as f64 + 0.5);
                        if centre.distance(q) < reach {
                            prop_assert!(!is_object(&image, x, y), "region {} disc at {q:?} covers object pixel ({x}, {y})", r.id);
                        }
                    }
                }
            }
        }
    }
}
