//! A textured tilted rectangle in front of a textured background plane, rendered into an exact
//! rectified pair (per pixel: the ray meets the planes, the texture is sampled at that 3-D point), so
//! the true depth, plane and 3-D contacts are known. Shared by the stereo tests and the service's.

use graspd::geometry::{Point3, Vec3, unit};
use graspd::stereo::Calibration;
use image::{GrayImage, Luma};

pub const CAL: Calibration = Calibration {
    fx: 500.0,
    fy: 500.0,
    cx: 160.0,
    cy: 120.0,
    baseline_m: 0.1,
    doffs_px: 0.0,
};

pub struct Scene {
    pub normal: Vec3,
    pub centre: Point3,
    pub e1: Vec3,
    pub e2: Vec3,
    pub half: [f64; 2],
    pub background_z_m: f64,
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
    pub fn new() -> Self {
        let tilt = 15f64.to_radians();
        let normal = Vec3::new(0.0, -tilt.sin(), -tilt.cos());
        let spin = 20f64.to_radians();
        let a = Vec3::x();
        let b = unit(normal.cross(&a)).unwrap();
        let e1 = a * spin.cos() - b * -spin.sin();
        let e2 = unit(normal.cross(&e1)).unwrap();
        Self {
            normal,
            centre: Point3::new(0.0, 0.0, 0.7),
            e1,
            e2,
            half: [0.06, 0.04],
            background_z_m: 1.0,
        }
    }

    pub fn offset(&self) -> f64 {
        self.normal.dot(&self.centre.coords)
    }

    /// Grey value seen along the ray from `origin` with direction `dir`.
    fn shade(&self, origin: Point3, dir: Vec3) -> u8 {
        let t = (self.offset() - self.normal.dot(&origin.coords)) / self.normal.dot(&dir);
        let p = origin + dir * t;
        let q = p - self.centre;
        let (s, r) = (q.dot(&self.e1), q.dot(&self.e2));
        let cell = 0.003;
        if s.abs() <= self.half[0] && r.abs() <= self.half[1] {
            return 150 + hash((s / cell).floor() as i64, (r / cell).floor() as i64, 1) % 100;
        }
        let t = (self.background_z_m - origin.z) / dir.z;
        let (x, y) = (origin.x + t * dir.x, origin.y + t * dir.y);
        hash((x / cell).floor() as i64, (y / cell).floor() as i64, 2) % 90
    }

    pub fn render(&self, origin_x_m: f64) -> GrayImage {
        GrayImage::from_fn(320, 240, |x, y| {
            let dir = CAL.ray(f64::from(x) + 0.5, f64::from(y) + 0.5);
            Luma([self.shade(Point3::new(origin_x_m, 0.0, 0.0), dir)])
        })
    }

    pub fn true_point(&self, u: f64, v: f64) -> Point3 {
        let ray = CAL.ray(u, v);
        Point3::from(ray * (self.offset() / self.normal.dot(&ray)))
    }
}
