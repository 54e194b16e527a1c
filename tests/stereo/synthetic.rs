//! A textured tilted rectangle in front of a textured background plane, rendered into an exact
//! rectified pair (per pixel: the ray meets the planes, the texture is sampled at that 3-D point), so
//! the true depth, plane and 3-D contacts are known.

use graspd::cancel::Cancel;
use graspd::params::PlanParams;
use graspd::pipeline::plan_stereo_gray;
use graspd::stereo::{Calibration, StereoParams, Vec3};
use image::{GrayImage, Luma};

const CAL: Calibration = Calibration {
    fx: 500.0,
    fy: 500.0,
    cx: 160.0,
    cy: 120.0,
    baseline_m: 0.1,
    doffs_px: 0.0,
};

struct Scene {
    normal: Vec3,
    centre: Vec3,
    e1: Vec3,
    e2: Vec3,
    half: [f64; 2],
    background_z_m: f64,
}

fn hash(i: i64, j: i64, salt: u64) -> u8 {
    let mut h = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ salt;
    h ^= h >> 29;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 32;
    (h & 0xFF) as u8
}

impl Scene {
    fn new() -> Self {
        let tilt = 15f64.to_radians();
        let normal = Vec3([0.0, -tilt.sin(), -tilt.cos()]);
        let spin = 20f64.to_radians();
        let a = Vec3([1.0, 0.0, 0.0]);
        let b = normal.cross(a).normalized().unwrap();
        let e1 = a.scale(spin.cos()).minus(b.scale(-spin.sin()));
        let e2 = normal.cross(e1).normalized().unwrap();
        Self {
            normal,
            centre: Vec3([0.0, 0.0, 0.7]),
            e1,
            e2,
            half: [0.06, 0.04],
            background_z_m: 1.0,
        }
    }

    fn offset(&self) -> f64 {
        self.normal.dot(self.centre)
    }

    /// Grey value seen along the ray from `origin` with direction `dir`.
    fn shade(&self, origin: Vec3, dir: Vec3) -> u8 {
        let t = (self.offset() - self.normal.dot(origin)) / self.normal.dot(dir);
        let p = Vec3([
            origin.0[0] + t * dir.0[0],
            origin.0[1] + t * dir.0[1],
            origin.0[2] + t * dir.0[2],
        ]);
        let q = p.minus(self.centre);
        let (s, r) = (q.dot(self.e1), q.dot(self.e2));
        let cell = 0.003;
        if s.abs() <= self.half[0] && r.abs() <= self.half[1] {
            return 150 + hash((s / cell).floor() as i64, (r / cell).floor() as i64, 1) % 100;
        }
        let t = (self.background_z_m - origin.0[2]) / dir.0[2];
        let (x, y) = (origin.0[0] + t * dir.0[0], origin.0[1] + t * dir.0[1]);
        hash((x / cell).floor() as i64, (y / cell).floor() as i64, 2) % 90
    }

    fn render(&self, origin_x_m: f64) -> GrayImage {
        GrayImage::from_fn(320, 240, |x, y| {
            let dir = Vec3(CAL.ray(f64::from(x) + 0.5, f64::from(y) + 0.5));
            Luma([self.shade(Vec3([origin_x_m, 0.0, 0.0]), dir)])
        })
    }

    fn true_point(&self, u: f64, v: f64) -> Vec3 {
        let ray = Vec3(CAL.ray(u, v));
        ray.scale(self.offset() / self.normal.dot(ray))
    }
}

#[test]
fn a_tilted_textured_rectangle_is_lifted_to_its_true_plane_depth_and_contacts() {
    let scene = Scene::new();
    let (left, right) = (scene.render(0.0), scene.render(CAL.baseline_m));
    let mut stereo = StereoParams::default();
    stereo.disparity.num_disparities = 96;
    let params = PlanParams::default();
    let (db, map) = plan_stereo_gray(&left, &right, &CAL, &params, &stereo, &Cancel::default())
        .unwrap()
        .expect("not cancelled");
    let info = &db.stereo;
    assert!(map.valid_count() > 0);
    let plane = info.plane.expect("plane fitted");
    let angle_deg = plane
        .normal
        .dot(scene.normal)
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees();
    println!(
        "coverage {:.1} %, plane normal off by {angle_deg:.3} deg, rms {:.2} mm, depth {:?} m",
        100.0 * info.coverage,
        plane.rms_m * 1e3,
        info.depth_m
    );
    assert!(angle_deg < 2.0, "normal {angle_deg} deg off (tolerance 2 deg)");
    let centroid = db.database.object.as_ref().unwrap().features.centroid;
    let true_depth = scene.true_point(centroid.x, centroid.y).0[2];
    let depth = info.depth_m.unwrap();
    assert!(
        (depth - true_depth).abs() < 0.01 * true_depth,
        "depth {depth} vs {true_depth} (tolerance 1 %)"
    );
    assert!(!db.database.grasps.best.is_empty(), "the rectangle has grasps");
    for g in &db.database.grasps.best {
        let approach = g.approach.unwrap();
        assert!(
            approach.dot(scene.normal) < -0.99,
            "approach points into the surface"
        );
        for c in &g.contacts {
            let truth = scene.true_point(c.point.x, c.point.y);
            let err_m = c.point_m.unwrap().minus(truth).norm();
            assert!(
                err_m < 0.002,
                "contact {:?}: {err_m} m off (tolerance 2 mm)",
                c.point
            );
            let n = c.normal.unwrap();
            assert!(
                n.dot(plane.normal).abs() < 1e-9,
                "lifted normal lies in the plane (tolerance 1e-9)"
            );
        }
    }
    let json = serde_json::to_value(&db).unwrap();
    assert!(json["stereo"]["plane"]["normal"].is_array());
    assert!(json["grasps"]["best"][0]["contacts"][0]["point_m"].is_array());
}

#[test]
fn a_metric_finger_radius_is_planned_in_pixels_at_the_object_depth() {
    let scene = Scene::new();
    let (left, right) = (scene.render(0.0), scene.render(CAL.baseline_m));
    let mut stereo = StereoParams::default();
    stereo.disparity.num_disparities = 96;
    stereo.finger_radius_m = Some(0.005);
    let (db, _) = plan_stereo_gray(
        &left,
        &right,
        &CAL,
        &PlanParams::default(),
        &stereo,
        &Cancel::default(),
    )
    .unwrap()
    .unwrap();
    let mpp = db.stereo.metres_per_px.unwrap();
    assert!((db.stereo.finger_radius_px - 0.005 / mpp).abs() < 1e-9);
    assert_eq!(db.database.params.finger_radius_px, db.stereo.finger_radius_px);
}

#[test]
fn a_pair_without_depth_warns_that_no_plane_was_fitted() {
    let mut left = GrayImage::new(120, 80);
    for y in 20..60 {
        for x in 30..90 {
            left.put_pixel(x, y, Luma([200]));
        }
    }
    let mut stereo = StereoParams::default();
    stereo.disparity.num_disparities = 16;
    let (db, _) = plan_stereo_gray(
        &left,
        &left.clone(),
        &CAL,
        &PlanParams::default(),
        &stereo,
        &Cancel::default(),
    )
    .unwrap()
    .unwrap();
    // Identical images: every disparity is 0, at infinity for doffs = 0, so no point has a depth.
    assert!(db.stereo.plane.is_none());
    assert!(db.database.warnings.iter().any(|w| w.code == "no_top_plane"));
    assert!(!db.database.grasps.best.is_empty());
    assert!(
        db.database
            .grasps
            .best
            .iter()
            .all(|g| g.approach.is_none() && g.contacts[0].point_m.is_none())
    );
}
