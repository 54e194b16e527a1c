//! Visual features of the object region from its moments: size, centre of mass, main axis, box.
//!
//! The moments come from the traced boundary by Green's theorem, in O(perimeter) rather than
//! O(pixels): the crack boundary encloses exactly the union of the object's unit pixel squares, so
//! for its vertices (x_k, y_k) with c_k = x_k y_{k+1} - x_{k+1} y_k
//!
//! ```text
//! A = sum c_k / 2,   int x = sum (x_k + x_{k+1}) c_k / 6,   int x^2 = sum (x_k^2 + x_k x_{k+1} + x_{k+1}^2) c_k / 12,
//! int xy = sum (2 x_k y_k + x_k y_{k+1} + x_{k+1} y_k + 2 x_{k+1} y_{k+1}) c_k / 24
//! ```
//!
//! (and likewise for y), summed exactly in 128-bit integers since the vertices are integers. The
//! centroid of the squares is the mean of the pixel centres; each unit square adds 1/12 to the
//! continuous variances in x and y, which is subtracted to give the covariance C of the pixel
//! centres. The main axis is C's principal eigenvector, at orientation
//! theta = atan2(2 C_xy, C_xx - C_yy) / 2 measured from +x towards +y (clockwise as displayed, since
//! y points down). The axis lengths are those of the ellipse with the same second moments,
//! 4 sqrt(lambda), as in MATLAB's regionprops.

use super::trace::Contour;
use crate::geometry::Point2;
use serde::Serialize;

#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct ObjectFeatures {
    pub area_px: f64,
    /// Centre of mass, px.
    pub centroid: Point2,
    /// Main-axis angle from +x towards +y (clockwise as displayed), radians in (-pi/2, pi/2].
    pub orientation_rad: f64,
    pub major_axis_px: f64,
    pub minor_axis_px: f64,
    /// `[x0, y0, x1, y1]`: pixel edges of the smallest box holding the object (x1, y1 exclusive).
    pub bbox: [u32; 4],
}

/// Features of the region enclosed by a traced outer boundary (holes count as object, as the mask
/// stage fills them); `None` for an empty contour.
pub fn object_features(contour: &Contour) -> Option<ObjectFeatures> {
    let points = &contour.points;
    if points.len() < 4 {
        return None;
    }
    let (mut a2, mut sx6, mut sy6) = (0i128, 0i128, 0i128);
    let (mut sxx12, mut syy12, mut sxy24) = (0i128, 0i128, 0i128);
    let (mut x0, mut y0, mut x1, mut y1) =
        (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for (k, p) in points.iter().enumerate() {
        let q = points[(k + 1) % points.len()];
        let (xa, ya, xb, yb) = (p.x as i128, p.y as i128, q.x as i128, q.y as i128);
        let c = xa * yb - xb * ya;
        a2 += c;
        sx6 += (xa + xb) * c;
        sy6 += (ya + yb) * c;
        sxx12 += (xa * xa + xa * xb + xb * xb) * c;
        syy12 += (ya * ya + ya * yb + yb * yb) * c;
        sxy24 += (2 * xa * ya + xa * yb + xb * ya + 2 * xb * yb) * c;
        x0 = x0.min(p.x);
        y0 = y0.min(p.y);
        x1 = x1.max(p.x);
        y1 = y1.max(p.y);
    }
    // Counter-clockwise as displayed has a negative raw shoelace sum; the ratios below do not care.
    if a2 == 0 {
        return None;
    }
    let a = a2 as f64 / 2.0;
    let mx = sx6 as f64 / 6.0 / a;
    let my = sy6 as f64 / 6.0 / a;
    let cxx = sxx12 as f64 / 12.0 / a - mx * mx - 1.0 / 12.0;
    let cyy = syy12 as f64 / 12.0 / a - my * my - 1.0 / 12.0;
    let cxy = sxy24 as f64 / 24.0 / a - mx * my;
    let half_trace = 0.5 * (cxx + cyy);
    let disc = (0.25 * (cxx - cyy).powi(2) + cxy * cxy).sqrt();
    let lambda_major = (half_trace + disc).max(0.0);
    let lambda_minor = (half_trace - disc).max(0.0);
    let mut orientation_rad = 0.5 * (2.0 * cxy).atan2(cxx - cyy);
    if orientation_rad <= -std::f64::consts::FRAC_PI_2 {
        orientation_rad += std::f64::consts::PI;
    }
    Some(ObjectFeatures {
        area_px: a.abs(),
        centroid: Point2::new(mx, my),
        orientation_rad,
        major_axis_px: 4.0 * lambda_major.sqrt(),
        minor_axis_px: 4.0 * lambda_minor.sqrt(),
        bbox: [x0 as u32, y0 as u32, x1 as u32, y1 as u32],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contour::trace_outer_boundary;
    use crate::mask::Mask;

    fn features_of(mask: &Mask) -> ObjectFeatures {
        object_features(&trace_outer_boundary(mask).expect("an object")).expect("features")
    }

    /// The same moments summed over the pixels directly, as an independent check.
    fn brute_force(mask: &Mask) -> (f64, Point2, f64, f64, f64) {
        let (mut n, mut sx, mut sy, mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for y in 0..mask.height() as i64 {
            for x in 0..mask.width() as i64 {
                if mask.get(x, y) {
                    let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
                    n += 1.0;
                    sx += cx;
                    sy += cy;
                    sxx += cx * cx;
                    sxy += cx * cy;
                    syy += cy * cy;
                }
            }
        }
        let (mx, my) = (sx / n, sy / n);
        (
            n,
            Point2::new(mx, my),
            sxx / n - mx * mx,
            sxy / n - mx * my,
            syy / n - my * my,
        )
    }

    proptest::proptest! {
        #[test]
        fn boundary_moments_equal_pixel_moments_of_any_hole_free_region(
            bits in proptest::collection::vec(proptest::bool::ANY, 64),
        ) {
            // An 8x8 pattern plus a full first row keeps one 8-connected region for the tracer;
            // its holes are filled first, as the mask stage does.
            let raw = Mask::from_fn(8, 9, |x, y| y == 0 || bits[(y as usize - 1) * 8 + x as usize]);
            let contour = trace_outer_boundary(&raw).unwrap();
            let filled = Mask::from_fn(8, 9, |x, y| {
                let c = Point2::new(x as f64 + 0.5, y as f64 + 0.5);
                crate::geometry::point_in_polygon(c, &contour.points)
            });
            let (n, centroid, cxx, cxy, cyy) = brute_force(&filled);
            let f = object_features(&contour).unwrap();
            proptest::prop_assert!((f.area_px - n).abs() < 1e-9);
            proptest::prop_assert!(f.centroid.distance(centroid) < 1e-9);
            let disc = (0.25 * (cxx - cyy).powi(2) + cxy * cxy).sqrt();
            let major = 4.0 * (0.5 * (cxx + cyy) + disc).max(0.0).sqrt();
            let minor = 4.0 * (0.5 * (cxx + cyy) - disc).max(0.0).sqrt();
            proptest::prop_assert!((f.major_axis_px - major).abs() < 1e-6 && (f.minor_axis_px - minor).abs() < 1e-6);
            let theta = 0.5 * (2.0 * cxy).atan2(cxx - cyy);
            if (cxx - cyy).abs() + cxy.abs() > 1e-6 {
                let d = (f.orientation_rad - theta).rem_euclid(std::f64::consts::PI);
                proptest::prop_assert!(d.min(std::f64::consts::PI - d) < 1e-6);
            }
        }
    }

    #[test]
    fn a_rectangle_has_its_centre_its_box_and_a_horizontal_main_axis() {
        let mask = Mask::from_fn(200, 100, |x, y| (10..110).contains(&x) && (5..85).contains(&y));
        let f = features_of(&mask);
        assert_eq!(f.area_px, 8000.0);
        assert!(f.centroid.distance(Point2::new(60.0, 45.0)) < 1e-9);
        assert_eq!(f.bbox, [10, 5, 110, 85]);
        assert!(f.orientation_rad.abs() < 1e-9);
        // Uniform bar of length L: variance (L^2 - 1) / 12 over pixel centres (tolerance 1e-6).
        let expected_major = 4.0 * ((100.0f64 * 100.0 - 1.0) / 12.0).sqrt();
        assert!((f.major_axis_px - expected_major).abs() < 1e-6);
    }

    #[test]
    fn a_diagonal_bar_points_down_and_right_as_displayed() {
        let mask = Mask::from_fn(60, 60, |x, y| (x as i32 - y as i32).abs() <= 1 && x > 5 && x < 55);
        let f = features_of(&mask);
        assert!(
            (f.orientation_rad - std::f64::consts::FRAC_PI_4).abs() < 1e-2,
            "{}",
            f.orientation_rad
        );
        assert!(f.major_axis_px > 5.0 * f.minor_axis_px);
    }
}
