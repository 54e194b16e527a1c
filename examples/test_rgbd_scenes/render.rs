//! Rendered RGB-D scenes: a pinhole camera looking down at a table, with boxes and cylinders
//! standing on it (and the walls of a tote), ray-cast at each pixel centre. Colour: each surface's
//! base colour lit by one distant light (Lambert, with an ambient share) and Gaussian noise; depth:
//! the hit's z in millimetres with a sensor-like noise (sigma 1.5e-3 z^2 m), a sparse random
//! dropout, and holes along depth edges (a structured-light sensor's shadow); labels: the part
//! hit (tote walls and table are background).

use image::{GrayImage, Luma, Rgb, RgbImage};

pub const WIDTH_PX: u32 = 640;
pub const HEIGHT_PX: u32 = 480;

/// The camera of every scene (px).
pub const FX: f64 = 525.0;
pub const FY: f64 = 525.0;
pub const CX: f64 = 319.5;
pub const CY: f64 = 239.5;

type V3 = [f64; 3];

fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale(a: V3, k: f64) -> V3 {
    [a[0] * k, a[1] * k, a[2] * k]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// What stands on the table, in the table's frame (m): x along the image's x, y away from the
/// camera, z up.
#[derive(Clone, Copy, Debug)]
pub enum Solid {
    /// Centre (x, y), half sides, height, yaw (rad).
    Box {
        x: f64,
        y: f64,
        half: [f64; 2],
        height: f64,
        yaw: f64,
    },
    Cylinder {
        x: f64,
        y: f64,
        radius: f64,
        height: f64,
    },
}

#[derive(Clone, Debug)]
pub struct Part {
    pub solid: Solid,
    pub colour: V3,
    /// Labelled (a part) or not (a tote's wall).
    pub labelled: bool,
    /// Height of the solid's bottom over the table, m: 0 on the table, above it on another part
    /// (a shelf's).
    pub base_m: f64,
}

pub struct Scene {
    pub name: &'static str,
    /// Angle between the optical axis and the table's normal, degrees; distance along the axis to
    /// the table, m.
    pub tilt_deg: f64,
    pub distance_m: f64,
    pub parts: Vec<Part>,
    pub seed: u64,
}

/// The rendered frame.
pub struct Frame {
    pub rgb: RgbImage,
    /// Millimetres, 0 = no data.
    pub depth_mm: image::ImageBuffer<Luma<u16>, Vec<u16>>,
    pub labels: GrayImage,
}

impl Frame {
    /// `rgb` as PNG bytes, as a client sends it.
    pub fn color_png(&self) -> Vec<u8> {
        png(image::DynamicImage::ImageRgb8(self.rgb.clone()))
    }

    /// `depth_mm` as 16-bit PNG bytes, as a client sends it.
    pub fn depth_png(&self) -> Vec<u8> {
        png(image::DynamicImage::ImageLuma16(self.depth_mm.clone()))
    }
}

fn png(image: image::DynamicImage) -> Vec<u8> {
    let mut bytes = std::io::Cursor::new(Vec::new());
    image
        .write_to(&mut bytes, image::ImageFormat::Png)
        .expect("PNG in memory");
    bytes.into_inner()
}

struct Noise(u64);
impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// The table's frame in the camera's: origin (where the optical axis meets the table), x, y, up.
fn table_frame(scene: &Scene) -> (V3, V3, V3, V3) {
    let t = scene.tilt_deg.to_radians();
    let up = [0.0, -t.sin(), -t.cos()];
    let ex = [1.0, 0.0, 0.0];
    let ey = [0.0, -t.cos(), t.sin()];
    (scale([0.0, 0.0, 1.0], scene.distance_m), ex, ey, up)
}

/// Table-frame `v` in the frame of a box at (x, y) turned by `yaw`: a point when `shift`, else a
/// direction.
fn box_frame(x: f64, y: f64, yaw: f64, v: V3, shift: bool) -> V3 {
    let (c, s) = (yaw.cos(), yaw.sin());
    let (px, py) = if shift { (v[0] - x, v[1] - y) } else { (v[0], v[1]) };
    [c * px + s * py, -s * px + c * py, v[2]]
}

/// The nearest hit of a ray (table-frame origin `o` and direction `d`) with a solid: (t, normal).
fn hit(solid: &Solid, o: V3, d: V3) -> Option<(f64, V3)> {
    match *solid {
        Solid::Box {
            x,
            y,
            half,
            height,
            yaw,
        } => {
            let (c, s) = (yaw.cos(), yaw.sin());
            let rot = |v: V3, shift: bool| box_frame(x, y, yaw, v, shift);
            let (lo_o, lo_d) = (rot(o, true), rot(d, false));
            let (lo, hi) = ([-half[0], -half[1], 0.0], [half[0], half[1], height]);
            let (mut t0, mut t1, mut axis) = (f64::NEG_INFINITY, f64::INFINITY, 0usize);
            for k in 0..3 {
                if lo_d[k].abs() < 1e-15 {
                    if lo_o[k] < lo[k] || lo_o[k] > hi[k] {
                        return None;
                    }
                    continue;
                }
                let (a, b) = ((lo[k] - lo_o[k]) / lo_d[k], (hi[k] - lo_o[k]) / lo_d[k]);
                let (a, b) = (a.min(b), a.max(b));
                if a > t0 {
                    t0 = a;
                    axis = k;
                }
                t1 = t1.min(b);
            }
            if t0 > t1 || t0 <= 0.0 {
                return None;
            }
            let mut n = [0.0; 3];
            n[axis] = -lo_d[axis].signum();
            // Back to the table frame.
            Some((t0, [c * n[0] - s * n[1], s * n[0] + c * n[1], n[2]]))
        }
        Solid::Cylinder { x, y, radius, height } => {
            let mut best: Option<(f64, V3)> = None;
            // The top cap.
            if d[2].abs() > 1e-15 {
                let t = (height - o[2]) / d[2];
                let p = add(o, scale(d, t));
                if t > 0.0 && (p[0] - x).powi(2) + (p[1] - y).powi(2) <= radius * radius {
                    best = Some((t, [0.0, 0.0, 1.0]));
                }
            }
            let (ox, oy) = (o[0] - x, o[1] - y);
            let a = d[0] * d[0] + d[1] * d[1];
            let b = 2.0 * (ox * d[0] + oy * d[1]);
            let cc = ox * ox + oy * oy - radius * radius;
            let disc = b * b - 4.0 * a * cc;
            if a > 1e-15 && disc >= 0.0 {
                let t = (-b - disc.sqrt()) / (2.0 * a);
                let p = add(o, scale(d, t));
                if t > 0.0 && (0.0..=height).contains(&p[2]) && best.is_none_or(|(bt, _)| t < bt) {
                    best = Some((t, [(p[0] - x) / radius, (p[1] - y) / radius, 0.0]));
                }
            }
            best
        }
    }
}

/// Distance from table-frame point `p` to the surface of `solid`, m (the absolute value of its
/// signed distance field).
fn surface_distance(solid: &Solid, p: V3) -> f64 {
    let outside_inside = |d: &[f64]| {
        let outside = d.iter().map(|v| v.max(0.0).powi(2)).sum::<f64>().sqrt();
        let inside = d.iter().copied().fold(f64::NEG_INFINITY, f64::max).min(0.0);
        (outside + inside).abs()
    };
    match *solid {
        Solid::Box {
            x,
            y,
            half,
            height,
            yaw,
        } => {
            let q = box_frame(x, y, yaw, p, true);
            let q = [q[0], q[1], q[2] - 0.5 * height];
            outside_inside(&[
                q[0].abs() - half[0],
                q[1].abs() - half[1],
                q[2].abs() - 0.5 * height,
            ])
        }
        Solid::Cylinder { x, y, radius, height } => {
            let r = (p[0] - x).hypot(p[1] - y);
            outside_inside(&[r - radius, (p[2] - 0.5 * height).abs() - 0.5 * height])
        }
    }
}

/// Distance from camera-frame point `p` (m) to the surface of the part labelled `label`, m.
pub fn part_distance_m(scene: &Scene, label: u8, p: V3) -> f64 {
    let (origin, ex, ey, up) = table_frame(scene);
    let q = [p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]];
    let in_table = [dot(q, ex), dot(q, ey), dot(q, up)];
    let part = scene
        .parts
        .iter()
        .filter(|part| part.labelled)
        .nth(usize::from(label) - 1)
        .expect("a label of the scene");
    surface_distance(&part.solid, [in_table[0], in_table[1], in_table[2] - part.base_m])
}

/// The table's plane in the camera frame: unit normal towards the camera and offset, n . X = c.
pub fn table_plane(scene: &Scene) -> (V3, f64) {
    let (origin, _, _, up) = table_frame(scene);
    (up, dot(up, origin))
}

/// What a camera at camera-frame `eye` (m, the scene's camera translated) sees through pixel
/// position (u, v): the distance t along the ray (z = 1, so the depth from the eye), the surface's
/// normal and base colour, its label and the table-frame point.
struct Seen {
    t: f64,
    normal: V3,
    colour: V3,
    label: u8,
    point: V3,
}

/// The label of each part (0 for unlabelled walls, k for the k-th labelled part).
fn labels_of(scene: &Scene) -> Vec<u8> {
    let mut k = 0u8;
    scene
        .parts
        .iter()
        .map(|p| {
            if p.labelled {
                k += 1;
                k
            } else {
                0
            }
        })
        .collect()
}

fn cast(scene: &Scene, labels: &[u8], eye: V3, u: f64, v: f64) -> Option<Seen> {
    let (origin, ex, ey, up) = table_frame(scene);
    let to_table = |v: V3| [dot(v, ex), dot(v, ey), dot(v, up)];
    let camera_in_table = to_table(add(eye, scale(origin, -1.0)));
    let ray = [(u - CX) / FX, (v - CY) / FY, 1.0];
    let d = to_table(ray);
    // The table (z = 0 in its frame).
    let mut nearest: Option<(f64, V3, V3, u8)> = None;
    if d[2] < 0.0 {
        let t = -camera_in_table[2] / d[2];
        let p = add(camera_in_table, scale(d, t));
        let grain = 0.06 * ((p[0] * 90.0).sin() * (p[1] * 7.0).cos());
        nearest = Some((t, [0.0, 0.0, 1.0], [0.62 + grain, 0.55 + grain, 0.45 + grain], 0));
    }
    for (part, &l) in scene.parts.iter().zip(labels) {
        let origin = [
            camera_in_table[0],
            camera_in_table[1],
            camera_in_table[2] - part.base_m,
        ];
        if let Some((t, n)) = hit(&part.solid, origin, d)
            && nearest.is_none_or(|(bt, ..)| t < bt)
        {
            nearest = Some((t, n, part.colour, l));
        }
    }
    nearest.map(|(t, normal, colour, label)| Seen {
        t,
        normal,
        colour,
        label,
        point: add(camera_in_table, scale(d, t)),
    })
}

/// The light's direction, table frame.
fn light() -> V3 {
    let l = [0.3, -0.4, 1.0];
    let n = dot(l, l).sqrt();
    scale(l, 1.0 / n)
}

/// The baseline of the rendered stereo pairs, m: the right camera is the scene's camera moved
/// this far along its x axis (a rectified pair, doffs 0).
pub const STEREO_BASELINE_M: f64 = 0.12;

/// A 0..1 value per 4 mm cell of the table frame: the texture every surface of a stereo pair
/// carries (a matcher needs one; the RGB-D frames' flat colours would leave the parts blank).
fn texture(p: V3) -> f64 {
    let cell = |x: f64| (x / 0.004).floor() as i64 as u64;
    let mut h = cell(p[0]).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ cell(p[1]).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ cell(p[2]).wrapping_mul(0x1656_67B1_9E37_79F9);
    h ^= h >> 29;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 32;
    (h & 0xFFFF) as f64 / 65535.0
}

/// A rectified grey stereo pair of the scene: the left camera is the scene's camera, the right
/// one [`STEREO_BASELINE_M`] along its x axis; each surface's lit colour as luminance times a
/// texture of 4 mm cells fixed to the surface, with a grey level of noise per image.
pub fn render_stereo(scene: &Scene) -> (GrayImage, GrayImage) {
    let light = light();
    let labels = labels_of(scene);
    let mut noise = Noise(scene.seed.wrapping_mul(0xD6E8_FEB8_6659_FD93) | 1);
    let mut view = |eye: V3| {
        GrayImage::from_fn(WIDTH_PX, HEIGHT_PX, |u, v| {
            let grey =
                cast(scene, &labels, eye, f64::from(u) + 0.5, f64::from(v) + 0.5).map_or(0.0, |seen| {
                    let shade = 0.35 + 0.65 * dot(seen.normal, light).max(0.0);
                    let luminance = 0.3 * seen.colour[0] + 0.59 * seen.colour[1] + 0.11 * seen.colour[2];
                    255.0 * luminance * shade * (0.55 + 0.45 * texture(seen.point))
                });
            Luma([(grey + noise.normal()).round().clamp(0.0, 255.0) as u8])
        })
    };
    let left = view([0.0; 3]);
    let right = view([STEREO_BASELINE_M, 0.0, 0.0]);
    (left, right)
}

/// Ray-cast the scene.
pub fn render(scene: &Scene) -> Frame {
    let light = light();
    let mut noise = Noise(scene.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    let (w, h) = (WIDTH_PX as usize, HEIGHT_PX as usize);
    let mut z_m = vec![0.0f64; w * h];
    let mut label = vec![0u8; w * h];
    let mut rgb = RgbImage::new(WIDTH_PX, HEIGHT_PX);
    let labels = labels_of(scene);
    for v in 0..h {
        for u in 0..w {
            let nearest = cast(scene, &labels, [0.0; 3], u as f64 + 0.5, v as f64 + 0.5)
                .map(|seen| (seen.t, seen.normal, seen.colour, seen.label));
            let i = v * w + u;
            if let Some((t, n, colour, l)) = nearest {
                // t is along `ray`, whose z is 1: the depth is t.
                z_m[i] = t;
                label[i] = l;
                let shade = 0.35 + 0.65 * dot(n, light).max(0.0);
                let px = colour.map(|c| {
                    (255.0 * c * shade + 2.0 * noise.normal())
                        .round()
                        .clamp(0.0, 255.0) as u8
                });
                rgb.put_pixel(u as u32, v as u32, Rgb(px));
            }
        }
    }
    // Depth: noise, then holes along depth edges (half of the pixels there) and a sparse dropout.
    let mut depth_mm = image::ImageBuffer::new(WIDTH_PX, HEIGHT_PX);
    for v in 0..h {
        for u in 0..w {
            let i = v * w + u;
            let z = z_m[i];
            let edge = [
                (u > 0).then(|| i - 1),
                (u + 1 < w).then(|| i + 1),
                (v > 0).then(|| i - w),
                (v + 1 < h).then(|| i + w),
            ]
            .into_iter()
            .flatten()
            .any(|n| (z_m[n] - z).abs() > 0.03);
            let drop = (edge && noise.uniform() < 0.5) || noise.uniform() < 0.005;
            let noisy = z + 1.5e-3 * z * z * noise.normal();
            let mm = if drop || z <= 0.0 {
                0
            } else {
                (noisy * 1000.0).round().clamp(1.0, 65535.0) as u16
            };
            depth_mm.put_pixel(u as u32, v as u32, Luma([mm]));
        }
    }
    Frame {
        rgb,
        depth_mm,
        labels: GrayImage::from_raw(WIDTH_PX, HEIGHT_PX, label).expect("size"),
    }
}

fn part(solid: Solid, colour: V3) -> Part {
    Part {
        solid,
        colour,
        labelled: true,
        base_m: 0.0,
    }
}

/// Ten separated parts on a table, 35 degrees from its normal at 0.8 m: the RGB-D cost
/// benchmark's frame (rendered when it runs, not committed).
pub fn ten_objects() -> Scene {
    let boxes = |x, y, a, b, height, yaw| Solid::Box {
        x,
        y,
        half: [a, b],
        height,
        yaw,
    };
    let can = |x, y, radius, height| Solid::Cylinder { x, y, radius, height };
    Scene {
        name: "ten_objects",
        tilt_deg: 35.0,
        distance_m: 0.8,
        seed: 4,
        parts: vec![
            part(boxes(-0.24, -0.12, 0.04, 0.03, 0.05, 0.2), [0.8, 0.2, 0.15]),
            part(boxes(-0.08, -0.13, 0.03, 0.05, 0.03, -0.4), [0.2, 0.6, 0.25]),
            part(can(0.08, -0.12, 0.03, 0.08), [0.2, 0.3, 0.8]),
            part(boxes(0.24, -0.1, 0.05, 0.025, 0.04, 0.6), [0.9, 0.85, 0.8]),
            part(can(-0.22, 0.03, 0.025, 0.06), [0.85, 0.7, 0.2]),
            part(boxes(-0.06, 0.02, 0.045, 0.035, 0.07, 0.1), [0.55, 0.25, 0.6]),
            part(can(0.1, 0.03, 0.02, 0.1), [0.3, 0.7, 0.7]),
            part(boxes(0.25, 0.05, 0.03, 0.03, 0.06, -0.2), [0.15, 0.15, 0.2]),
            part(boxes(-0.15, 0.17, 0.06, 0.02, 0.03, 0.0), [0.95, 0.5, 0.1]),
            part(can(0.12, 0.18, 0.035, 0.05), [0.6, 0.6, 0.6]),
        ],
    }
}

/// A shelf on the table (an unlabelled grey box 12 cm tall) with a red box standing on it (label
/// 1), and a can on the table beside it (label 2): the support of the box is the shelf's top, not
/// the table. Rendered by the tests that need it, not committed.
pub fn shelf() -> Scene {
    let boxes = |x, y, a, b, height| Solid::Box {
        x,
        y,
        half: [a, b],
        height,
        yaw: 0.0,
    };
    let shelf_m = 0.12;
    Scene {
        name: "shelf",
        tilt_deg: 40.0,
        distance_m: 0.8,
        seed: 5,
        parts: vec![
            Part {
                solid: boxes(0.03, 0.04, 0.04, 0.03, 0.05),
                colour: [0.8, 0.2, 0.15],
                labelled: true,
                base_m: shelf_m,
            },
            part(
                Solid::Cylinder {
                    x: -0.2,
                    y: -0.06,
                    radius: 0.035,
                    height: 0.09,
                },
                [0.2, 0.3, 0.8],
            ),
            Part {
                solid: boxes(0.05, 0.05, 0.14, 0.1, shelf_m),
                colour: [0.55, 0.55, 0.5],
                labelled: false,
                base_m: 0.0,
            },
        ],
    }
}

/// The scenes: separated boxes and cylinders on a table; a touching pair of boxes of different
/// heights and a can against a box; parts in a tote (walls out of the picture at its edges).
pub fn scenes() -> Vec<Scene> {
    let boxes = |x, y, a, b, height, yaw| Solid::Box {
        x,
        y,
        half: [a, b],
        height,
        yaw,
    };
    let can = |x, y, radius, height| Solid::Cylinder { x, y, radius, height };
    let wall = |x, y, a, b| Part {
        solid: boxes(x, y, a, b, 0.15, 0.0),
        colour: [0.3, 0.35, 0.6],
        labelled: false,
        base_m: 0.0,
    };
    vec![
        Scene {
            name: "table",
            tilt_deg: 50.0,
            distance_m: 0.9,
            seed: 1,
            parts: vec![
                part(boxes(-0.18, 0.05, 0.05, 0.035, 0.06, 0.3), [0.8, 0.2, 0.15]),
                part(boxes(0.0, -0.08, 0.04, 0.06, 0.04, -0.5), [0.2, 0.6, 0.25]),
                part(boxes(0.17, 0.1, 0.03, 0.03, 0.09, 0.0), [0.9, 0.85, 0.8]),
                part(can(0.05, 0.12, 0.035, 0.11), [0.2, 0.3, 0.8]),
                part(can(-0.05, 0.02, 0.025, 0.05), [0.85, 0.7, 0.2]),
            ],
        },
        Scene {
            name: "touching",
            tilt_deg: 45.0,
            distance_m: 0.8,
            seed: 2,
            parts: vec![
                part(boxes(-0.06, 0.0, 0.05, 0.04, 0.05, 0.0), [0.75, 0.25, 0.2]),
                part(boxes(0.04, 0.0, 0.05, 0.04, 0.12, 0.0), [0.75, 0.3, 0.25]),
                part(can(0.0, -0.1, 0.03, 0.1), [0.2, 0.35, 0.75]),
                part(boxes(0.07, -0.1, 0.04, 0.03, 0.04, 0.0), [0.9, 0.9, 0.85]),
            ],
        },
        Scene {
            name: "tote",
            tilt_deg: 20.0,
            distance_m: 0.7,
            seed: 3,
            parts: vec![
                wall(0.0, 0.33, 0.5, 0.01),
                wall(0.0, -0.33, 0.5, 0.01),
                wall(0.42, 0.0, 0.01, 0.4),
                wall(-0.42, 0.0, 0.01, 0.4),
                part(boxes(-0.1, 0.05, 0.05, 0.04, 0.05, 0.4), [0.85, 0.6, 0.2]),
                part(can(0.1, 0.0, 0.04, 0.08), [0.3, 0.7, 0.3]),
                part(boxes(0.02, -0.12, 0.06, 0.03, 0.03, -0.2), [0.7, 0.2, 0.6]),
            ],
        },
    ]
}
