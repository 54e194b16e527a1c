//! The project's own test images, drawn in code: six tool-like silhouettes (hammer, spoon, wrench,
//! a bracket with notches, a ring with a hole, an L-bracket) with anti-aliased edges and sensor
//! noise, so that the pipeline meets grey edges and a noisy background rather than only 0 and 255.
//!
//! Each shape is a union and difference of polygons and discs in a local frame, rotated by a fixed
//! angle and placed on the canvas. A pixel's coverage c is the fraction of its 4 x 4 supersamples
//! (at (i + 1/2) / 4 of the pixel) inside the shape; its grey level is
//! round(background + (object - background) c + sigma z), clamped to 0..=255, where z is an
//! approximately standard normal sample (the sum of four uniforms from a fixed-seed splitmix64,
//! centred and scaled to unit variance: integer and float arithmetic only; the geometry uses the sine
//! and cosine of a few fixed angles). `examples/test_images/main.rs` writes them to
//! `tests/data/images/`, their ideal masks to `tests/data/masks/`; the pipeline tests draw them
//! again and compare pixel for pixel with the committed files, so the two cannot drift apart.
//!
//! This file is included with `#[path]` by the example and by `tests/pipeline`, and by the scene
//! drawing (`examples/test_scenes/draw.rs`), which reuses its shapes, supersampling and generator;
//! it depends on the `image` crate only.

use image::{GrayImage, Luma};

/// Supersamples per pixel side: 16 samples per pixel, coverage in steps of 1/16.
pub const SUPERSAMPLES: u32 = 4;

/// A region of the plane, in a shape's local frame (pixels, y down).
pub enum Shape {
    /// A simple polygon (even-odd rule), vertices in order.
    Polygon(Vec<[f64; 2]>),
    /// A closed disc.
    Disc { centre: [f64; 2], radius: f64 },
    /// Points in any of the shapes.
    Union(Vec<Shape>),
    /// Points in the first shape and not in the second.
    Minus(Box<Shape>, Box<Shape>),
}

impl Shape {
    pub fn contains(&self, x: f64, y: f64) -> bool {
        match self {
            Shape::Polygon(vertices) => polygon_contains(vertices, x, y),
            Shape::Disc { centre, radius } => {
                let (dx, dy) = (x - centre[0], y - centre[1]);
                dx * dx + dy * dy <= radius * radius
            }
            Shape::Union(parts) => parts.iter().any(|s| s.contains(x, y)),
            Shape::Minus(keep, cut) => keep.contains(x, y) && !cut.contains(x, y),
        }
    }
}

pub fn polygon_contains(vertices: &[[f64; 2]], x: f64, y: f64) -> bool {
    let mut inside = false;
    let n = vertices.len();
    for i in 0..n {
        let [xi, yi] = vertices[i];
        let [xj, yj] = vertices[(i + n - 1) % n];
        if (yi > y) != (yj > y) && x < xj + (y - yj) * (xi - xj) / (yi - yj) {
            inside = !inside;
        }
    }
    inside
}

/// The axis-aligned rectangle [x0, x1] x [y0, y1] as a polygon.
pub fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Shape {
    Shape::Polygon(vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
}

pub fn disc(x: f64, y: f64, radius: f64) -> Shape {
    Shape::Disc {
        centre: [x, y],
        radius,
    }
}

pub fn minus(keep: Shape, cut: Shape) -> Shape {
    Shape::Minus(Box::new(keep), Box::new(cut))
}

/// One test image: a shape, where it sits on the canvas, and its grey levels.
pub struct TestImage {
    /// File stem under `tests/data/images/`.
    pub name: &'static str,
    pub width_px: u32,
    pub height_px: u32,
    /// The shape, in its local frame.
    pub shape: Shape,
    /// Where the local origin lands on the canvas (pixels).
    pub centre_px: [f64; 2],
    /// Rotation of the local frame on the canvas, from +x towards +y (clockwise as displayed).
    pub angle_deg: f64,
    /// Grey level of the background and of the object, before noise.
    pub background: f64,
    pub object: f64,
    /// Standard deviation of the sensor noise, grey levels.
    pub noise_sigma: f64,
    pub seed: u64,
}

/// splitmix64: a 64-bit generator with a fixed seed (deterministic test noise).
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1), 53 bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Approximately standard normal: the sum of four uniforms (mean 2, variance 1/3), centred and
    /// scaled to unit variance.
    pub fn normal(&mut self) -> f64 {
        let sum: f64 = (0..4).map(|_| self.uniform()).sum();
        (sum - 2.0) * 3f64.sqrt()
    }
}

impl TestImage {
    /// How many of the pixel's supersamples lie inside the shape (0 to 16).
    fn covered_samples(&self, x: u32, y: u32, sin: f64, cos: f64) -> u32 {
        let mut inside = 0;
        for i in 0..SUPERSAMPLES {
            for j in 0..SUPERSAMPLES {
                let sx = f64::from(x) + (f64::from(i) + 0.5) / f64::from(SUPERSAMPLES);
                let sy = f64::from(y) + (f64::from(j) + 0.5) / f64::from(SUPERSAMPLES);
                // Canvas to local frame: the inverse rotation about the centre.
                let (dx, dy) = (sx - self.centre_px[0], sy - self.centre_px[1]);
                let (lx, ly) = (cos * dx + sin * dy, -sin * dx + cos * dy);
                inside += u32::from(self.shape.contains(lx, ly));
            }
        }
        inside
    }

    /// The rendered picture: coverage by supersampling, then the grey levels and the noise.
    pub fn render(&self) -> GrayImage {
        let (sin, cos) = self.angle_deg.to_radians().sin_cos();
        let mut rng = SplitMix64(self.seed);
        let samples = f64::from(SUPERSAMPLES * SUPERSAMPLES);
        GrayImage::from_fn(self.width_px, self.height_px, |x, y| {
            let coverage = f64::from(self.covered_samples(x, y, sin, cos)) / samples;
            let level = self.background
                + (self.object - self.background) * coverage
                + self.noise_sigma * rng.normal();
            Luma([level.round().clamp(0.0, 255.0) as u8])
        })
    }

    /// The ideal segmentation, without noise: 255 where at least half of the pixel is object, else 0.
    pub fn mask(&self) -> GrayImage {
        let (sin, cos) = self.angle_deg.to_radians().sin_cos();
        GrayImage::from_fn(self.width_px, self.height_px, |x, y| {
            let half = 2 * self.covered_samples(x, y, sin, cos) >= SUPERSAMPLES * SUPERSAMPLES;
            Luma([if half { 255 } else { 0 }])
        })
    }
}

/// Light object on a dark background, the common case.
const DARK_BACKGROUND: f64 = 24.0;
const LIGHT_OBJECT: f64 = 222.0;
const NOISE_SIGMA: f64 = 3.0;

/// Every committed test image, in file order.
pub fn test_images() -> Vec<TestImage> {
    vec![hammer(), spoon(), wrench(), bracket_notch(), ring(), l_bracket()]
}

/// A claw hammer at 640 x 480 (the benchmarks' size): a handle with a rounded end and a head whose
/// claw is split by a V notch, narrow at its root (no fingertip reaches there).
fn hammer() -> TestImage {
    let handle = Shape::Union(vec![rect(-230.0, -14.0, 140.0, 14.0), disc(-230.0, 0.0, 14.0)]);
    let head = Shape::Polygon(vec![
        [128.0, -100.0],
        [192.0, -100.0],
        [192.0, 10.0],
        [178.0, 85.0],
        [160.0, 30.0],
        [142.0, 85.0],
        [128.0, 10.0],
    ]);
    TestImage {
        name: "hammer",
        width_px: 640,
        height_px: 480,
        shape: Shape::Union(vec![handle, head]),
        centre_px: [330.0, 250.0],
        angle_deg: -25.0,
        background: DARK_BACKGROUND,
        object: LIGHT_OBJECT,
        noise_sigma: NOISE_SIGMA,
        seed: 1,
    }
}

/// A spoon at 256 x 256: an elliptical bowl (a 64-gon) and a tapering handle with a rounded end.
fn spoon() -> TestImage {
    let bowl = Shape::Polygon(
        (0..64)
            .map(|k| {
                let t = f64::from(k) * std::f64::consts::TAU / 64.0;
                [55.0 + 42.0 * t.cos(), 28.0 * t.sin()]
            })
            .collect(),
    );
    let handle = Shape::Polygon(vec![[20.0, -5.0], [-105.0, -9.0], [-105.0, 9.0], [20.0, 5.0]]);
    TestImage {
        name: "spoon",
        width_px: 256,
        height_px: 256,
        shape: Shape::Union(vec![bowl, handle, disc(-105.0, 0.0, 9.0)]),
        centre_px: [124.0, 130.0],
        angle_deg: 40.0,
        background: DARK_BACKGROUND,
        object: LIGHT_OBJECT,
        noise_sigma: NOISE_SIGMA,
        seed: 2,
    }
}

/// An open-end wrench at 320 x 240, dark on a light background: a handle and two round heads, each
/// with a jaw cut into it (26 px and 18 px wide).
fn wrench() -> TestImage {
    let handle = rect(-110.0, -11.0, 70.0, 11.0);
    let big_head = minus(disc(92.0, 0.0, 34.0), rect(96.0, -13.0, 140.0, 13.0));
    let small_head = minus(
        disc(-124.0, 0.0, 24.0),
        Shape::Polygon(vec![
            [-128.0, -9.0],
            [-160.0, -17.0],
            [-160.0, 17.0],
            [-128.0, 9.0],
        ]),
    );
    TestImage {
        name: "wrench",
        width_px: 320,
        height_px: 240,
        shape: Shape::Union(vec![handle, big_head, small_head]),
        centre_px: [158.0, 122.0],
        angle_deg: -15.0,
        background: 200.0,
        object: 45.0,
        noise_sigma: NOISE_SIGMA,
        seed: 3,
    }
}

/// A flat bracket at 300 x 220 with a narrow slot (8 px: narrower than two default fingertip radii)
/// in its top edge, a wide notch (30 px) in its bottom edge, and two mounting holes.
fn bracket_notch() -> TestImage {
    let plate = rect(-110.0, -60.0, 110.0, 60.0);
    let cuts = Shape::Union(vec![
        rect(-34.0, -61.0, -26.0, -20.0),
        rect(30.0, 30.0, 60.0, 61.0),
        disc(-80.0, 25.0, 10.0),
        disc(80.0, -30.0, 10.0),
    ]);
    TestImage {
        name: "bracket_notch",
        width_px: 300,
        height_px: 220,
        shape: minus(plate, cuts),
        centre_px: [150.0, 110.0],
        angle_deg: 8.0,
        background: DARK_BACKGROUND,
        object: LIGHT_OBJECT,
        noise_sigma: NOISE_SIGMA,
        seed: 4,
    }
}

/// A ring at 256 x 256 (outer radius 96 px, hole 48 px): the pipeline fills holes, so it plans the
/// outer circle.
fn ring() -> TestImage {
    TestImage {
        name: "ring",
        width_px: 256,
        height_px: 256,
        shape: minus(disc(0.0, 0.0, 96.0), disc(0.0, 0.0, 48.0)),
        centre_px: [128.0, 128.0],
        angle_deg: 0.0,
        background: DARK_BACKGROUND,
        object: LIGHT_OBJECT,
        noise_sigma: NOISE_SIGMA,
        seed: 5,
    }
}

/// An L-bracket at 280 x 240: two 40 px arms (170 and 150 px long) meeting at a reflex corner.
fn l_bracket() -> TestImage {
    TestImage {
        name: "l_bracket",
        width_px: 280,
        height_px: 240,
        shape: Shape::Polygon(vec![
            [-85.0, -75.0],
            [-45.0, -75.0],
            [-45.0, 35.0],
            [85.0, 35.0],
            [85.0, 75.0],
            [-85.0, 75.0],
        ]),
        centre_px: [140.0, 120.0],
        angle_deg: 12.0,
        background: DARK_BACKGROUND,
        object: LIGHT_OBJECT,
        noise_sigma: NOISE_SIGMA,
        seed: 6,
    }
}
