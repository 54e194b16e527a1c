//! Drawn colour scenes with their per-pixel truth, for the segmentation tests: a desk under uneven
//! light with vignetting and grain, a back-lit plate in a dark frame, and a reference pair with
//! soft shadows. Deterministic (a seeded LCG), so a failure reproduces.

use crate::mask::Mask;
use crate::mask::blur::gaussian_blur;
use image::{GrayImage, Rgb, RgbImage};

/// One drawn object and the pixels it covers.
pub struct Object {
    pub name: &'static str,
    pub truth: Mask,
}

/// A picture, its objects, and (reference scenes) the pixels in shadow but not under an object.
pub struct Scene {
    pub rgb: RgbImage,
    pub objects: Vec<Object>,
    pub shadow: Option<Mask>,
}

/// Deterministic pseudo-random numbers: a 64-bit LCG, Box-Muller for normals.
pub struct Noise(u64);

impl Noise {
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    pub fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// A shape to draw, in pixel coordinates.
#[derive(Clone, Copy)]
pub enum Shape {
    Disc {
        cx: f64,
        cy: f64,
        r: f64,
    },
    Ring {
        cx: f64,
        cy: f64,
        r_out: f64,
        r_in: f64,
    },
    /// A rectangle of half sides (a, b) rotated by `deg` about its centre.
    Bar {
        cx: f64,
        cy: f64,
        a: f64,
        b: f64,
        deg: f64,
    },
    /// An ellipse of half axes (a, b) rotated by `deg`.
    Ellipse {
        cx: f64,
        cy: f64,
        a: f64,
        b: f64,
        deg: f64,
    },
}

impl Shape {
    pub fn contains(&self, x: f64, y: f64) -> bool {
        match *self {
            Shape::Disc { cx, cy, r } => (x - cx).powi(2) + (y - cy).powi(2) <= r * r,
            Shape::Ring { cx, cy, r_out, r_in } => {
                let d2 = (x - cx).powi(2) + (y - cy).powi(2);
                d2 <= r_out * r_out && d2 > r_in * r_in
            }
            Shape::Bar { cx, cy, a, b, deg } => {
                let (u, v) = rotate(x - cx, y - cy, deg);
                u.abs() <= a && v.abs() <= b
            }
            Shape::Ellipse { cx, cy, a, b, deg } => {
                let (u, v) = rotate(x - cx, y - cy, deg);
                (u / a).powi(2) + (v / b).powi(2) <= 1.0
            }
        }
    }

    pub fn mask(&self, w: u32, h: u32) -> Mask {
        Mask::from_fn(w, h, |x, y| self.contains(x as f64 + 0.5, y as f64 + 0.5))
    }
}

fn rotate(x: f64, y: f64, deg: f64) -> (f64, f64) {
    let (s, c) = deg.to_radians().sin_cos();
    (c * x + s * y, -s * x + c * y)
}

/// Uneven light: brighter to the right, vignetting towards the corners (a factor in ~[0.5, 1.15]).
pub fn light(x: f64, y: f64, w: f64, h: f64) -> f64 {
    let (dx, dy) = ((x - w / 2.0) / (w / 2.0), (y - h / 2.0) / (h / 2.0));
    (0.75 + 0.4 * x / w) * (1.0 - 0.17 * (dx * dx + dy * dy))
}

/// A wood-like table: base colour, grain lines, lit by [`light`].
pub fn table(w: u32, h: u32) -> Vec<[f64; 3]> {
    let base = [140.0, 125.0, 100.0];
    let (wf, hf) = (w as f64, h as f64);
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x as f64, y as f64)))
        .map(|(x, y)| {
            let grain = 6.0 * (y / 6.0 + 3.0 * (x / 50.0).sin()).sin();
            let l = light(x, y, wf, hf);
            base.map(|c| (c + grain) * l)
        })
        .collect()
}

/// Paint `colour` (lit by [`light`]) over `shape`.
fn paint(linear: &mut [[f64; 3]], w: u32, h: u32, shape: &Shape, colour: [f64; 3]) {
    for y in 0..h {
        for x in 0..w {
            if shape.contains(x as f64 + 0.5, y as f64 + 0.5) {
                let l = light(x as f64, y as f64, w as f64, h as f64);
                linear[(y * w + x) as usize] = colour.map(|c| c * l);
            }
        }
    }
}

/// Lens blur of `sigma_px`, then grain of `grain` grey per channel, then quantise.
fn expose(linear: &[[f64; 3]], w: u32, h: u32, sigma_px: f64, grain: f64, noise: &mut Noise) -> RgbImage {
    let planes: Vec<GrayImage> = (0..3)
        .map(|c| {
            let raw = linear
                .iter()
                .map(|p| p[c].round().clamp(0.0, 255.0) as u8)
                .collect();
            gaussian_blur(&GrayImage::from_raw(w, h, raw).unwrap(), sigma_px)
        })
        .collect();
    RgbImage::from_fn(w, h, |x, y| {
        Rgb(std::array::from_fn(|c| {
            let v = planes[c].get_pixel(x, y)[0] as f64 + grain * noise.normal();
            v.round().clamp(0.0, 255.0) as u8
        }))
    })
}

fn scaled(shape: Shape, k: f64) -> Shape {
    match shape {
        Shape::Disc { cx, cy, r } => Shape::Disc {
            cx: cx * k,
            cy: cy * k,
            r: r * k,
        },
        Shape::Ring { cx, cy, r_out, r_in } => Shape::Ring {
            cx: cx * k,
            cy: cy * k,
            r_out: r_out * k,
            r_in: r_in * k,
        },
        Shape::Bar { cx, cy, a, b, deg } => Shape::Bar {
            cx: cx * k,
            cy: cy * k,
            a: a * k,
            b: b * k,
            deg,
        },
        Shape::Ellipse { cx, cy, a, b, deg } => Shape::Ellipse {
            cx: cx * k,
            cy: cy * k,
            a: a * k,
            b: b * k,
            deg,
        },
    }
}

/// The desk's objects, laid out for 640 x 480: (name, shape, colour before the light).
fn desk_objects() -> Vec<(&'static str, Shape, [f64; 3])> {
    vec![
        (
            "dark cap",
            Shape::Disc {
                cx: 120.0,
                cy: 130.0,
                r: 45.0,
            },
            [40.0, 38.0, 35.0],
        ),
        (
            "white box",
            Shape::Bar {
                cx: 330.0,
                cy: 110.0,
                a: 60.0,
                b: 35.0,
                deg: 0.0,
            },
            [235.0, 235.0, 228.0],
        ),
        // Rec. 709 luma 124.9 against the table's 126.4: as bright as the table, only red.
        (
            "red lighter",
            Shape::Ellipse {
                cx: 480.0,
                cy: 320.0,
                a: 60.0,
                b: 32.0,
                deg: 30.0,
            },
            [230.0, 95.0, 110.0],
        ),
        (
            "yellow pencil",
            Shape::Bar {
                cx: 250.0,
                cy: 330.0,
                a: 100.0,
                b: 6.0,
                deg: 20.0,
            },
            [200.0, 170.0, 40.0],
        ),
        (
            "coin",
            Shape::Disc {
                cx: 560.0,
                cy: 110.0,
                r: 16.0,
            },
            [175.0, 168.0, 160.0],
        ),
        (
            "grey ring",
            Shape::Ring {
                cx: 110.0,
                cy: 360.0,
                r_out: 40.0,
                r_in: 18.0,
            },
            [80.0, 82.0, 86.0],
        ),
    ]
}

/// A desk under uneven light (brighter to the right, vignetting), wood grain and pixel grain, with
/// six objects: darker, lighter, a red one of the table's luminance, a thin pencil, a small coin,
/// a ring.
pub fn desk(w: u32, h: u32, seed: u64) -> Scene {
    let k = w as f64 / 640.0;
    let mut linear = table(w, h);
    let mut objects = Vec::new();
    for (name, shape, colour) in desk_objects() {
        let shape = scaled(shape, k);
        paint(&mut linear, w, h, &shape, colour);
        objects.push(Object {
            name,
            truth: shape.mask(w, h),
        });
    }
    let rgb = expose(&linear, w, h, 1.0, 4.0, &mut Noise::new(seed));
    Scene {
        rgb,
        objects,
        shadow: None,
    }
}

/// A back-lit plate (bright, falling off by 6 % towards its edges) inside a dark frame, with dark parts
/// on it, one of them 12 px from the plate's edge.
pub fn back_lit_plate(w: u32, h: u32, seed: u64) -> Scene {
    let k = w as f64 / 640.0;
    let plate = (80.0 * k, 60.0 * k, 560.0 * k, 420.0 * k);
    let (pcx, pcy) = ((plate.0 + plate.2) / 2.0, (plate.1 + plate.3) / 2.0);
    let mut linear: Vec<[f64; 3]> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x as f64 + 0.5, y as f64 + 0.5)))
        .map(|(x, y)| {
            if x >= plate.0 && x < plate.2 && y >= plate.1 && y < plate.3 {
                let r2 = ((x - pcx) / (plate.2 - pcx)).powi(2) + ((y - pcy) / (plate.3 - pcy)).powi(2);
                let v = 230.0 * (1.0 - 0.06 * r2);
                [v, v, v - 6.0]
            } else {
                let v = 22.0 + 10.0 * x / w as f64;
                [v, v, v + 3.0]
            }
        })
        .collect();
    let parts = [
        (
            "disc",
            Shape::Disc {
                cx: 200.0,
                cy: 160.0,
                r: 35.0,
            },
        ),
        (
            "bar",
            Shape::Bar {
                cx: 380.0,
                cy: 170.0,
                a: 70.0,
                b: 12.0,
                deg: 30.0,
            },
        ),
        (
            "washer",
            Shape::Ring {
                cx: 230.0,
                cy: 320.0,
                r_out: 40.0,
                r_in: 16.0,
            },
        ),
        (
            "nut",
            Shape::Disc {
                cx: 400.0,
                cy: 320.0,
                r: 18.0,
            },
        ),
        (
            "edge part",
            Shape::Bar {
                cx: 520.0,
                cy: 300.0,
                a: 16.0,
                b: 40.0,
                deg: 0.0,
            },
        ),
    ];
    let mut objects = Vec::new();
    for (name, shape) in parts {
        let shape = scaled(shape, k);
        for y in 0..h {
            for x in 0..w {
                if shape.contains(x as f64 + 0.5, y as f64 + 0.5) {
                    linear[(y * w + x) as usize] = [28.0, 28.0, 30.0];
                }
            }
        }
        objects.push(Object {
            name,
            truth: shape.mask(w, h),
        });
    }
    let rgb = expose(&linear, w, h, 1.2, 3.0, &mut Noise::new(seed));
    Scene {
        rgb,
        objects,
        shadow: None,
    }
}

/// Intersection over union of `found` and `truth`, counting `found` only within `margin` px of
/// `truth`'s bounding box (so another object elsewhere is not counted against this one).
pub fn local_iou(found: &Mask, truth: &Mask, margin: i64) -> f64 {
    let (w, h) = (truth.width() as i64, truth.height() as i64);
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, -1, -1);
    for y in 0..h {
        for x in 0..w {
            if truth.get(x, y) {
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            }
        }
    }
    let (mut inter, mut union) = (0u64, 0u64);
    for y in (y0 - margin).max(0)..=(y1 + margin).min(h - 1) {
        for x in (x0 - margin).max(0)..=(x1 + margin).min(w - 1) {
            let (f, t) = (found.get(x, y), truth.get(x, y));
            inter += u64::from(f && t);
            union += u64::from(f || t);
        }
    }
    inter as f64 / union.max(1) as f64
}

/// The sizes of the 8-connected blobs of `found` that lie entirely more than `margin` px from every
/// object of `truth` (false objects).
pub fn false_blobs(found: &Mask, objects: &[&Mask], margin: i64) -> Vec<u64> {
    let (w, h) = (found.width() as i64, found.height() as i64);
    let near = Mask::from_fn(w as u32, h as u32, |x, y| {
        let (x, y) = (x as i64, y as i64);
        objects
            .iter()
            .any(|t| (-margin..=margin).any(|dy| (-margin..=margin).any(|dx| t.get(x + dx, y + dy))))
    });
    let mut seen = Mask::new(w as u32, h as u32);
    let mut sizes = Vec::new();
    for y in 0..h {
        for x in 0..w {
            if !found.get(x, y) || seen.get(x, y) {
                continue;
            }
            let (mut size, mut touches, mut stack) = (0u64, false, vec![(x, y)]);
            seen.set(x as u32, y as u32, true);
            while let Some((px, py)) = stack.pop() {
                size += 1;
                touches |= near.get(px, py);
                for (dx, dy) in [
                    (-1, -1),
                    (0, -1),
                    (1, -1),
                    (-1, 0),
                    (1, 0),
                    (-1, 1),
                    (0, 1),
                    (1, 1),
                ] {
                    let (qx, qy) = (px + dx, py + dy);
                    if found.get(qx, qy) && !seen.get(qx, qy) {
                        seen.set(qx as u32, qy as u32, true);
                        stack.push((qx, qy));
                    }
                }
            }
            if !touches {
                sizes.push(size);
            }
        }
    }
    sizes
}

/// Every object of `scene` found with IoU >= `min_iou`, and no false blob over `max_false_px`.
pub fn assert_objects_found(scene: &Scene, found: &Mask, min_iou: f64, max_false_px: u64) {
    // SCENE_DEBUG_DIR=folder: the picture and the mask, to look at when a test fails.
    if let Some(dir) = std::env::var_os("SCENE_DEBUG_DIR") {
        let dir = std::path::Path::new(&dir);
        let name = scene
            .objects
            .first()
            .map_or("scene", |o| o.name)
            .replace(' ', "_");
        scene
            .rgb
            .save(dir.join(format!("{name}_rgb.png")))
            .expect("writable");
        let bytes = found.as_bytes().iter().map(|&v| v * 255).collect();
        GrayImage::from_raw(found.width(), found.height(), bytes)
            .expect("size")
            .save(dir.join(format!("{name}_mask.png")))
            .expect("writable");
    }
    let mut report = Vec::new();
    for object in &scene.objects {
        let iou = local_iou(found, &object.truth, 6);
        report.push(format!("{}: {iou:.3}", object.name));
        assert!(iou >= min_iou, "IoU below {min_iou}: {}", report.join(", "));
    }
    let truths: Vec<&Mask> = scene.objects.iter().map(|o| &o.truth).collect();
    let blobs = false_blobs(found, &truths, 3);
    let largest = blobs.iter().copied().max().unwrap_or(0);
    assert!(
        largest <= max_false_px,
        "false blobs {:?} (largest {largest} px > {max_false_px}); IoU {}",
        blobs,
        report.join(", ")
    );
}

/// A reference pair: the empty desk, and the same desk (another exposure of `gain`, fresh grain)
/// with four coloured objects, each casting a soft shadow down and to the right (45 % darker at its
/// core, ~4 px penumbra). The scene's `shadow` is the shadowed table more than 4 px from any object.
pub fn reference_pair(w: u32, h: u32, seed: u64, gain: f64) -> (RgbImage, Scene) {
    let k = w as f64 / 640.0;
    let empty = table(w, h);
    let background = expose(&empty, w, h, 1.0, 4.0, &mut Noise::new(seed));
    let shapes = [
        (
            "blue cap",
            Shape::Disc {
                cx: 150.0,
                cy: 140.0,
                r: 45.0,
            },
            [40.0, 60.0, 150.0],
        ),
        (
            "white box",
            Shape::Bar {
                cx: 360.0,
                cy: 120.0,
                a: 60.0,
                b: 35.0,
                deg: 10.0,
            },
            [235.0, 235.0, 228.0],
        ),
        (
            "red lighter",
            Shape::Ellipse {
                cx: 460.0,
                cy: 330.0,
                a: 60.0,
                b: 32.0,
                deg: 30.0,
            },
            [230.0, 95.0, 110.0],
        ),
        (
            "green pen",
            Shape::Bar {
                cx: 220.0,
                cy: 340.0,
                a: 90.0,
                b: 7.0,
                deg: -25.0,
            },
            [40.0, 150.0, 70.0],
        ),
    ];
    let offset = (14.0 * k, 11.0 * k);
    let mut cast = GrayImage::new(w, h);
    let mut objects = Vec::new();
    for (name, shape, _) in &shapes {
        let shape = scaled(*shape, k);
        for y in 0..h {
            for x in 0..w {
                if shape.contains(x as f64 + 0.5 - offset.0, y as f64 + 0.5 - offset.1) {
                    cast.put_pixel(x, y, image::Luma([255]));
                }
            }
        }
        objects.push(Object {
            name,
            truth: shape.mask(w, h),
        });
    }
    let soft = gaussian_blur(&cast, 3.0 * k.max(0.5));
    let mut linear = empty;
    for (p, s) in linear.iter_mut().zip(soft.as_raw()) {
        let f = 1.0 - 0.45 * (*s as f64 / 255.0);
        *p = p.map(|c| c * f);
    }
    for ((_, shape, colour), _) in shapes.iter().zip(&objects) {
        paint(&mut linear, w, h, &scaled(*shape, k), *colour);
    }
    for p in &mut linear {
        *p = p.map(|c| c * gain);
    }
    let rgb = expose(&linear, w, h, 1.0, 4.0, &mut Noise::new(seed + 1000));
    let truths: Vec<&Mask> = objects.iter().map(|o| &o.truth).collect();
    let shadow = Mask::from_fn(w, h, |x, y| {
        soft.get_pixel(x, y)[0] > 25
            && !truths
                .iter()
                .any(|t| (-4i64..=4).any(|dy| (-4i64..=4).any(|dx| t.get(x as i64 + dx, y as i64 + dy))))
    });
    (
        background,
        Scene {
            rgb,
            objects,
            shadow: Some(shadow),
        },
    )
}
