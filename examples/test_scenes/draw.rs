//! The project's own multi-object test scenes, drawn in code: tool-like parts on textured, unevenly
//! lit desks, plates, cloth and totes, with soft or hard shadows, sensor noise and a label per part.
//!
//! A pixel's colour, per channel, is
//! round(light(p) (table(p) shade(p) (1 - c) + sum_k c_k part_k(p)) + sigma z), clamped to 0..=255,
//! where p is the pixel centre, c_k the share of its 4 x 4 supersamples (those of
//! `examples/test_images/draw.rs`) whose topmost part is part k, c = sum_k c_k, and z an approximately
//! standard normal sample of that file's fixed-seed generator, one per channel for each 2 x 2 block
//! of pixels (blocks in raster order). Shared by a block, the noise is correlated as a camera's is
//! after demosaicing, and the PNGs are half the size: independent noise per pixel made each picture
//! about 475 KB instead of 250 to 370 KB (sigma 2).
//! table(p) is a texture built from value noise (smoothstep-interpolated hashes on a lattice: wood
//! grain, a cloth weave, a back-lit plate in a dark frame, a tote, laminate, a cutting mat);
//! light(p) is (1 + g . (p - centre)) (1 + a / (1 + |p - h|^2 / r^2)) (1 - v |p - centre|^2 /
//! |corner - centre|^2): a gradient, a broad hotspot and vignetting; shade(p) = 1 - s m(p), with m the
//! share of a disc of offsets q (radius = the shadow's softness) for which p - offset - q lies in a
//! part: a darker table of unchanged chromaticity, as a shadow is. Only + - * / and sqrt are used
//! per pixel (the sine and cosine of each part's angle are taken once), so the pixels are the same
//! on every IEEE machine. A pixel's label is the part that covers at least half of its supersamples
//! (0 = table, shadow or uncovered), i.e. the visible part of each object.
//!
//! `examples/test_scenes/main.rs` writes each scene to `tests/data/scenes/<name>/` (`rgb.png`,
//! `labels.png` and, for the fixed-cell scenes, `background.png`: the same table and light with
//! another noise seed, no parts and no shadows); `tests/pipeline/test_scenes.rs` draws them again and
//! compares pixel for pixel. This file is included with `#[path]` by both, each of which also loads
//! `examples/test_images/draw.rs` as `single` beside it; it uses the `image` crate only.

// The single-object drawing (`examples/test_images/draw.rs`), which the including crate loads once
// as `single` beside this module (the pipeline tests load it for their own test too).
use super::single::{SUPERSAMPLES, Shape, SplitMix64, disc, minus, rect};
use image::{GrayImage, Luma, Rgb, RgbImage};

/// Every scene is 640 x 480, the benchmarks' size.
pub const WIDTH_PX: u32 = 640;
pub const HEIGHT_PX: u32 = 480;

/// One part lying on the support surface.
pub struct Part {
    /// The part's outline, in its local frame (px, y down).
    pub shape: Shape,
    /// Where the local origin lands on the canvas, px.
    pub centre_px: [f64; 2],
    /// Rotation of the local frame on the canvas, from +x towards +y (clockwise as displayed).
    pub angle_deg: f64,
    /// RGB under unit light, 0..255.
    pub colour: [f64; 3],
    /// Relative brightness change per px along the local x and y (a curved or tilted top).
    pub shading_per_px: [f64; 2],
}

/// What the parts lie on: each variant is a texture of the pixel centre, RGB under unit light.
pub enum Surface {
    /// Wood: wavy grain lines along x (period `grain_px`), fibres and knots of value noise.
    Wood {
        light: [f64; 3],
        dark: [f64; 3],
        grain_px: f64,
    },
    /// Woven cloth: threads `thread_px` wide, alternately along x and y, and a slow mottle.
    Cloth { colour: [f64; 3], thread_px: f64 },
    /// A bright back-lit plate (a rounded rectangle) inside a dark frame.
    Plate {
        frame: [f64; 3],
        plate: [f64; 3],
        rect_px: [f64; 4],
        corner_px: f64,
    },
    /// A tote on a floor: the floor, a bright rim band of `rim_px`, the inside whose floor darkens
    /// towards the walls over `wall_px`.
    Tote {
        floor: [f64; 3],
        rim: [f64; 3],
        inside: [f64; 3],
        rect_px: [f64; 4],
        corner_px: f64,
        rim_px: f64,
        wall_px: f64,
    },
    /// Laminate: a flat colour with a fine and a coarse mottle.
    Laminate { colour: [f64; 3] },
    /// A cutting mat: a flat colour with grid lines every `grid_px`.
    Mat {
        colour: [f64; 3],
        line: [f64; 3],
        grid_px: f64,
    },
}

/// The light on the scene (see the module doc for the formula).
pub struct Light {
    /// g: relative brightness change per px along x and y, from the image centre.
    pub gradient_per_px: [f64; 2],
    /// h, r, a: a broad hotspot's centre, radius and gain.
    pub hotspot_px: [f64; 2],
    pub hotspot_radius_px: f64,
    pub hotspot_gain: f64,
    /// v: the corners are darker than the centre by this share.
    pub vignette: f64,
}

/// The parts' shadows on the table.
pub struct Shadow {
    /// Where a part's shadow falls relative to the part, px.
    pub offset_px: [f64; 2],
    /// Radius of the penumbra, px (about 1 for a hard shadow).
    pub softness_px: f64,
    /// Share of the light the shadow's core takes away.
    pub strength: f64,
}

/// One test scene.
pub struct Scene {
    /// Folder under `tests/data/scenes/`.
    pub name: &'static str,
    pub surface: Surface,
    pub light: Light,
    pub shadow: Option<Shadow>,
    /// Bottom to top; label k + 1 is `parts[k]`.
    pub parts: Vec<Part>,
    /// Sensor noise, grey levels per channel.
    pub noise_sigma: f64,
    pub seed: u64,
    /// The noise seed of the empty scene, for the scenes of a fixed cell (they have a `background.png`).
    pub background_seed: Option<u64>,
}

/// A part with its rotation and canvas bounding box worked out once.
struct Placed<'a> {
    part: &'a Part,
    sin: f64,
    cos: f64,
    /// [x0, y0, x1, y1] on the canvas, px.
    bounds_px: [f64; 4],
}

impl<'a> Placed<'a> {
    fn new(part: &'a Part) -> Self {
        let (sin, cos) = part.angle_deg.to_radians().sin_cos();
        let [x0, y0, x1, y1] = local_bounds(&part.shape);
        let mut bounds_px = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
        for (lx, ly) in [(x0, y0), (x1, y0), (x1, y1), (x0, y1)] {
            // Local to canvas: the rotation, then the translation.
            let x = part.centre_px[0] + cos * lx - sin * ly;
            let y = part.centre_px[1] + sin * lx + cos * ly;
            bounds_px = [
                bounds_px[0].min(x),
                bounds_px[1].min(y),
                bounds_px[2].max(x),
                bounds_px[3].max(y),
            ];
        }
        Placed {
            part,
            sin,
            cos,
            bounds_px,
        }
    }

    fn local(&self, x: f64, y: f64) -> (f64, f64) {
        let (dx, dy) = (x - self.part.centre_px[0], y - self.part.centre_px[1]);
        (self.cos * dx + self.sin * dy, -self.sin * dx + self.cos * dy)
    }

    /// Whether the box [x0, x1] x [y0, y1] can meet the part.
    fn near(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> bool {
        let [bx0, by0, bx1, by1] = self.bounds_px;
        x1 >= bx0 && x0 <= bx1 && y1 >= by0 && y0 <= by1
    }

    fn contains(&self, x: f64, y: f64) -> bool {
        let (lx, ly) = self.local(x, y);
        self.part.shape.contains(lx, ly)
    }

    fn colour_at(&self, x: f64, y: f64) -> [f64; 3] {
        let (lx, ly) = self.local(x, y);
        let [sx, sy] = self.part.shading_per_px;
        let factor = 1.0 + sx * lx + sy * ly;
        self.part.colour.map(|c| c * factor)
    }
}

/// The bounding box [x0, y0, x1, y1] of a shape in its local frame.
fn local_bounds(shape: &Shape) -> [f64; 4] {
    match shape {
        Shape::Polygon(vertices) => vertices.iter().fold(
            [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY],
            |b, v| [b[0].min(v[0]), b[1].min(v[1]), b[2].max(v[0]), b[3].max(v[1])],
        ),
        Shape::Disc { centre, radius } => [
            centre[0] - radius,
            centre[1] - radius,
            centre[0] + radius,
            centre[1] + radius,
        ],
        Shape::Union(parts) => parts.iter().map(local_bounds).fold(
            [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY],
            |a, b| [a[0].min(b[0]), a[1].min(b[1]), a[2].max(b[2]), a[3].max(b[3])],
        ),
        Shape::Minus(keep, _) => local_bounds(keep),
    }
}

/// A lattice hash in [0, 1): splitmix64 of the seed and the two lattice indices.
fn lattice(i: i64, j: i64, seed: u64) -> f64 {
    let key = seed
        ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    SplitMix64(key).uniform()
}

/// Value noise in [0, 1): the lattice hashes (cells `cell_x_px` by `cell_y_px`) interpolated with
/// the smoothstep 3t^2 - 2t^3.
fn value_noise(x: f64, y: f64, cell_x_px: f64, cell_y_px: f64, seed: u64) -> f64 {
    let (u, v) = (x / cell_x_px, y / cell_y_px);
    let (fu, fv) = (u.floor(), v.floor());
    let (i, j) = (fu as i64, fv as i64);
    let smooth = |t: f64| t * t * (3.0 - 2.0 * t);
    let (tu, tv) = (smooth(u - fu), smooth(v - fv));
    let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
    let top = lerp(lattice(i, j, seed), lattice(i + 1, j, seed), tu);
    let bottom = lerp(lattice(i, j + 1, seed), lattice(i + 1, j + 1, seed), tu);
    lerp(top, bottom, tv)
}

fn mix(a: [f64; 3], b: [f64; 3], t: f64) -> [f64; 3] {
    [0, 1, 2].map(|k| a[k] + (b[k] - a[k]) * t)
}

fn scale(c: [f64; 3], factor: f64) -> [f64; 3] {
    c.map(|v| v * factor)
}

/// Signed distance from (x, y) to a rounded rectangle [x0, y0, x1, y1] with corner radius r, px
/// (negative inside).
fn rounded_rect_distance(x: f64, y: f64, rect_px: [f64; 4], r: f64) -> f64 {
    let [x0, y0, x1, y1] = rect_px;
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let (hx, hy) = ((x1 - x0) / 2.0 - r, (y1 - y0) / 2.0 - r);
    let (qx, qy) = ((x - cx).abs() - hx, (y - cy).abs() - hy);
    let outside = (qx.max(0.0) * qx.max(0.0) + qy.max(0.0) * qy.max(0.0)).sqrt();
    outside + qx.max(qy).min(0.0) - r
}

/// Share of a pixel inside a region whose signed distance is d: a one-pixel ramp (anti-aliasing).
fn inside_share(d: f64) -> f64 {
    (0.5 - d).clamp(0.0, 1.0)
}

/// Triangle wave in [0, 1] with period 1: 0 at integers, 1 at halves.
fn triangle(t: f64) -> f64 {
    1.0 - (2.0 * (t - t.floor()) - 1.0).abs()
}

impl Surface {
    fn colour(&self, x: f64, y: f64) -> [f64; 3] {
        match *self {
            Surface::Wood {
                light,
                dark,
                grain_px,
            } => {
                // Grain lines along x, bent by slow noise; fibres are noise stretched along x.
                let bend =
                    14.0 * value_noise(x, y, 160.0, 90.0, 11) + 4.0 * value_noise(x, y, 40.0, 25.0, 12);
                let line = triangle((y + bend) / grain_px);
                let fibres = value_noise(x, y, 30.0, 1.6, 13);
                let t = 0.55 * line * line * line + 0.15 * fibres + 0.15 * value_noise(x, y, 70.0, 70.0, 14);
                mix(light, dark, t.min(1.0))
            }
            Surface::Cloth { colour, thread_px } => {
                let (cx, cy) = ((x / thread_px).floor(), (y / thread_px).floor());
                // Over-under: a cell shows the thread along x or along y, alternately.
                let along_x = (cx + cy).rem_euclid(2.0) < 1.0;
                let across = if along_x {
                    triangle(y / thread_px)
                } else {
                    triangle(x / thread_px)
                };
                let mottle = value_noise(x, y, 55.0, 55.0, 21);
                scale(colour, 0.9 + 0.08 * across + 0.08 * mottle)
            }
            Surface::Plate {
                frame,
                plate,
                rect_px,
                corner_px,
            } => {
                let frame_grain = scale(frame, 0.9 + 0.2 * value_noise(x, y, 6.0, 6.0, 31));
                let plate_grain = scale(plate, 0.985 + 0.015 * value_noise(x, y, 25.0, 25.0, 32));
                let share = inside_share(rounded_rect_distance(x, y, rect_px, corner_px));
                mix(frame_grain, plate_grain, share)
            }
            Surface::Tote {
                floor,
                rim,
                inside,
                rect_px,
                corner_px,
                rim_px,
                wall_px,
            } => {
                let d = rounded_rect_distance(x, y, rect_px, corner_px);
                let floor_grain = scale(floor, 0.92 + 0.16 * value_noise(x, y, 4.0, 4.0, 41));
                // Inside the rim, the tote's floor darkens towards the walls.
                let depth = (-(d + rim_px) / wall_px).clamp(0.0, 1.0);
                let inner = scale(
                    inside,
                    (0.72 + 0.28 * depth) * (0.97 + 0.03 * value_noise(x, y, 20.0, 20.0, 42)),
                );
                let on_tote = inside_share(d);
                let in_inner = inside_share(d + rim_px);
                mix(floor_grain, mix(rim, inner, in_inner), on_tote)
            }
            Surface::Laminate { colour } => {
                let fine = value_noise(x, y, 5.0, 5.0, 51);
                let coarse = value_noise(x, y, 90.0, 90.0, 52);
                scale(colour, 0.95 + 0.02 * fine + 0.06 * coarse)
            }
            Surface::Mat {
                colour,
                line,
                grid_px,
            } => {
                // Distance to the nearest grid line, px; lines are 1.5 px wide.
                let dx = ((x / grid_px).round() * grid_px - x).abs();
                let dy = ((y / grid_px).round() * grid_px - y).abs();
                let share = inside_share(dx.min(dy) - 0.75);
                let base = scale(colour, 0.96 + 0.06 * value_noise(x, y, 35.0, 35.0, 61));
                mix(base, line, share)
            }
        }
    }
}

impl Light {
    fn at(&self, x: f64, y: f64) -> f64 {
        let (cx, cy) = (f64::from(WIDTH_PX) / 2.0, f64::from(HEIGHT_PX) / 2.0);
        let (dx, dy) = (x - cx, y - cy);
        let linear = 1.0 + self.gradient_per_px[0] * dx + self.gradient_per_px[1] * dy;
        let (hx, hy) = (x - self.hotspot_px[0], y - self.hotspot_px[1]);
        let r2 = self.hotspot_radius_px * self.hotspot_radius_px;
        let hotspot = 1.0 + self.hotspot_gain / (1.0 + (hx * hx + hy * hy) / r2);
        let vignette = 1.0 - self.vignette * (dx * dx + dy * dy) / (cx * cx + cy * cy);
        linear * hotspot * vignette
    }
}

impl Shadow {
    /// The offsets q of the penumbra: a 5 x 5 grid over the disc of radius `softness_px` (21 points).
    fn offsets(&self) -> Vec<[f64; 2]> {
        let step = self.softness_px / 2.0;
        let mut out = Vec::new();
        for i in -2i32..=2 {
            for j in -2i32..=2 {
                if i * i + j * j <= 4 {
                    out.push([
                        self.offset_px[0] + f64::from(i) * step,
                        self.offset_px[1] + f64::from(j) * step,
                    ]);
                }
            }
        }
        out
    }
}

impl Scene {
    /// The picture: parts, shadows, light and noise.
    pub fn render(&self) -> RgbImage {
        self.draw(true, self.seed)
    }

    /// The empty scene (same table and light, another noise seed, no parts, no shadows), for the
    /// scenes of a fixed cell.
    pub fn background(&self) -> Option<RgbImage> {
        self.background_seed.map(|seed| self.draw(false, seed))
    }

    /// 0 = table, k = `parts[k - 1]` where it covers at least half of the pixel.
    pub fn labels(&self) -> GrayImage {
        let placed: Vec<Placed> = self.parts.iter().map(Placed::new).collect();
        let mut counts = Vec::new();
        let half = SUPERSAMPLES * SUPERSAMPLES / 2;
        GrayImage::from_fn(WIDTH_PX, HEIGHT_PX, |x, y| {
            coverage(&placed, x, y, &mut counts);
            let top = counts
                .iter()
                .filter(|&&(_, n)| n >= half)
                .max_by_key(|&&(k, n)| (n, std::cmp::Reverse(k)));
            Luma([top.map_or(0, |&(k, _)| (k + 1) as u8)])
        })
    }

    fn draw(&self, with_parts: bool, seed: u64) -> RgbImage {
        let placed: Vec<Placed> = if with_parts {
            self.parts.iter().map(Placed::new).collect()
        } else {
            Vec::new()
        };
        let offsets = self.shadow.as_ref().map(Shadow::offsets).unwrap_or_default();
        let strength = self.shadow.as_ref().map_or(0.0, |s| s.strength);
        let blocks_x = WIDTH_PX.div_ceil(NOISE_BLOCK_PX);
        let blocks_y = HEIGHT_PX.div_ceil(NOISE_BLOCK_PX);
        let mut rng = SplitMix64(seed);
        let noise: Vec<[f64; 3]> = (0..blocks_x * blocks_y)
            .map(|_| [0; 3].map(|_| self.noise_sigma * rng.normal()))
            .collect();
        let mut counts = Vec::new();
        let samples = f64::from(SUPERSAMPLES * SUPERSAMPLES);
        RgbImage::from_fn(WIDTH_PX, HEIGHT_PX, |x, y| {
            let (px, py) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
            coverage(&placed, x, y, &mut counts);
            let covered: u32 = counts.iter().map(|&(_, n)| n).sum();
            let mut colour = [0.0; 3];
            if covered < SUPERSAMPLES * SUPERSAMPLES {
                let shaded = if offsets.is_empty() || placed.is_empty() {
                    0.0
                } else {
                    shadow_share(&placed, &offsets, px, py)
                };
                let table = scale(self.surface.colour(px, py), 1.0 - strength * shaded);
                let share = 1.0 - f64::from(covered) / samples;
                colour = scale(table, share);
            }
            for &(k, n) in &counts {
                let c = placed[k].colour_at(px, py);
                let share = f64::from(n) / samples;
                colour = [0, 1, 2].map(|i| colour[i] + c[i] * share);
            }
            let light = self.light.at(px, py);
            let z = noise[((y / NOISE_BLOCK_PX) * blocks_x + x / NOISE_BLOCK_PX) as usize];
            Rgb([0, 1, 2].map(|k| (colour[k] * light + z[k]).round().clamp(0.0, 255.0) as u8))
        })
    }
}

/// How many supersamples of pixel (x, y) each part covers, topmost part first in ties of
/// position: `counts` gets (part index, samples) for the parts with at least one.
fn coverage(placed: &[Placed], x: u32, y: u32, counts: &mut Vec<(usize, u32)>) {
    counts.clear();
    let (x0, y0) = (f64::from(x), f64::from(y));
    let near: Vec<usize> = (0..placed.len())
        .filter(|&k| placed[k].near(x0, y0, x0 + 1.0, y0 + 1.0))
        .collect();
    if near.is_empty() {
        return;
    }
    for i in 0..SUPERSAMPLES {
        for j in 0..SUPERSAMPLES {
            let sx = x0 + (f64::from(i) + 0.5) / f64::from(SUPERSAMPLES);
            let sy = y0 + (f64::from(j) + 0.5) / f64::from(SUPERSAMPLES);
            // The topmost part (the last drawn) owns the sample.
            if let Some(&k) = near.iter().rev().find(|&&k| placed[k].contains(sx, sy)) {
                match counts.iter_mut().find(|(c, _)| *c == k) {
                    Some((_, n)) => *n += 1,
                    None => counts.push((k, 1)),
                }
            }
        }
    }
}

/// The share of the penumbra offsets q for which (x, y) - q lies in some part.
fn shadow_share(placed: &[Placed], offsets: &[[f64; 2]], x: f64, y: f64) -> f64 {
    // Most of the table is far from every shadow: one box test per part rejects it.
    let (mut x0, mut y0, mut x1, mut y1) = (x, y, x, y);
    for q in offsets {
        (x0, y0, x1, y1) = (
            x0.min(x - q[0]),
            y0.min(y - q[1]),
            x1.max(x - q[0]),
            y1.max(y - q[1]),
        );
    }
    if !placed.iter().any(|p| p.near(x0, y0, x1, y1)) {
        return 0.0;
    }
    let hits = offsets
        .iter()
        .filter(|q| {
            let (sx, sy) = (x - q[0], y - q[1]);
            placed
                .iter()
                .any(|p| p.near(sx, sy, sx, sy) && p.contains(sx, sy))
        })
        .count();
    hits as f64 / offsets.len() as f64
}

// --- Part outlines (local frame, centred on the origin) ---

fn rounded_rect(w: f64, h: f64, r: f64) -> Shape {
    let (hw, hh) = (w / 2.0, h / 2.0);
    Shape::Union(vec![
        rect(-hw + r, -hh, hw - r, hh),
        rect(-hw, -hh + r, hw, hh - r),
        disc(-hw + r, -hh + r, r),
        disc(hw - r, -hh + r, r),
        disc(hw - r, hh - r, r),
        disc(-hw + r, hh - r, r),
    ])
}

fn ring(outer: f64, inner: f64) -> Shape {
    minus(disc(0.0, 0.0, outer), disc(0.0, 0.0, inner))
}

/// A regular hexagon of circumradius r (vertices at 0, 60, ... degrees), with a hole of radius `hole`.
fn hex_nut(r: f64, hole: f64) -> Shape {
    let s = r * 3f64.sqrt() / 2.0;
    let hexagon = Shape::Polygon(vec![
        [r, 0.0],
        [r / 2.0, s],
        [-r / 2.0, s],
        [-r, 0.0],
        [-r / 2.0, -s],
        [r / 2.0, -s],
    ]);
    minus(hexagon, disc(0.0, 0.0, hole))
}

/// An L: w x h, both arms `arm` thick, the corner at the bottom left.
fn l_shape(w: f64, h: f64, arm: f64) -> Shape {
    let (hw, hh) = (w / 2.0, h / 2.0);
    Shape::Polygon(vec![
        [-hw, -hh],
        [-hw + arm, -hh],
        [-hw + arm, hh - arm],
        [hw, hh - arm],
        [hw, hh],
        [-hw, hh],
    ])
}

/// A T: a bar w wide on top, a stem down to h, both `arm` thick.
fn t_shape(w: f64, h: f64, arm: f64) -> Shape {
    let (hw, hh, ha) = (w / 2.0, h / 2.0, arm / 2.0);
    Shape::Polygon(vec![
        [-hw, -hh],
        [hw, -hh],
        [hw, -hh + arm],
        [ha, -hh + arm],
        [ha, hh],
        [-ha, hh],
        [-ha, -hh + arm],
        [-hw, -hh + arm],
    ])
}

/// A U: w x h, open at the top, walls and base `arm` thick.
fn u_bracket(w: f64, h: f64, arm: f64) -> Shape {
    let (hw, hh) = (w / 2.0, h / 2.0);
    Shape::Polygon(vec![
        [-hw, -hh],
        [-hw + arm, -hh],
        [-hw + arm, hh - arm],
        [hw - arm, hh - arm],
        [hw - arm, -hh],
        [hw, -hh],
        [hw, hh],
        [-hw, hh],
    ])
}

/// An open-end wrench `length` long along x: a jawed head at +x, a handle, a ring end at -x.
fn wrench(length: f64) -> Shape {
    let (head_r, tail_r, handle_w) = (0.16 * length, 0.11 * length, 0.13 * length);
    let head_x = length / 2.0 - head_r;
    let tail_x = -length / 2.0 + tail_r;
    let jaw = 0.9 * head_r;
    let head = minus(
        disc(head_x, 0.0, head_r),
        rect(head_x + 0.15 * head_r, -jaw / 2.0, length, jaw / 2.0),
    );
    let tail = minus(disc(tail_x, 0.0, tail_r), disc(tail_x, 0.0, 0.5 * tail_r));
    let handle = rect(
        tail_x + 0.8 * tail_r,
        -handle_w / 2.0,
        head_x - 0.5 * head_r,
        handle_w / 2.0,
    );
    Shape::Union(vec![head, handle, tail])
}

/// A bar w x h with a round hole near each end.
fn bar_with_holes(w: f64, h: f64) -> Shape {
    let (hw, hh) = (w / 2.0, h / 2.0);
    let hole_x = hw - 0.6 * h;
    minus(
        rect(-hw, -hh, hw, hh),
        Shape::Union(vec![disc(-hole_x, 0.0, 0.25 * h), disc(hole_x, 0.0, 0.25 * h)]),
    )
}

/// A disc of radius r with a rectangular notch `notch_w` wide and `depth` deep cut into its +x side.
fn notched_disc(r: f64, notch_w: f64, depth: f64) -> Shape {
    minus(
        disc(0.0, 0.0, r),
        rect(r - depth, -notch_w / 2.0, r + 1.0, notch_w / 2.0),
    )
}

/// A triangle with side `side` (apex up) and a V notch in the middle of its base.
fn notched_triangle(side: f64) -> Shape {
    let half = side / 2.0;
    let height = side * 3f64.sqrt() / 2.0;
    let (top, base) = (-height / 2.0, height / 2.0);
    Shape::Polygon(vec![
        [0.0, top],
        [half, base],
        [0.12 * side, base],
        [0.0, base - 0.22 * side],
        [-0.12 * side, base],
        [-half, base],
    ])
}

/// A plate w x h with a slot (`slot_w` wide, half the height deep) in its top edge and a hole.
fn slotted_plate(w: f64, h: f64, slot_w: f64) -> Shape {
    let (hw, hh) = (w / 2.0, h / 2.0);
    minus(
        rect(-hw, -hh, hw, hh),
        Shape::Union(vec![
            rect(-0.2 * w - slot_w / 2.0, -hh - 1.0, -0.2 * w + slot_w / 2.0, 0.0),
            disc(0.28 * w, 0.0, 0.18 * h),
        ]),
    )
}

fn part(shape: Shape, centre_px: [f64; 2], angle_deg: f64, colour: [f64; 3]) -> Part {
    Part {
        shape,
        centre_px,
        angle_deg,
        colour,
        shading_per_px: [0.0, 0.0],
    }
}

/// Side of the square of pixels that share one noise sample.
const NOISE_BLOCK_PX: u32 = 2;

/// Sensor noise of every scene, grey levels per channel.
const NOISE_SIGMA: f64 = 2.0;

/// Every committed scene, in file order.
pub fn scenes() -> Vec<Scene> {
    vec![
        desk(),
        backlit_plate(),
        coins_cloth(),
        tote(),
        ten_objects(),
        reference_cell(),
    ]
}

/// A wooden desk under uneven light (brighter top left, a hotspot, vignetting) with five separated
/// parts of both polarities: a yellow pencil, a dark cap, a green L-bracket of about the wood's
/// luminance, a silver coin and a red lighter; soft shadows down and to the right.
fn desk() -> Scene {
    let mut coin = part(disc(0.0, 0.0, 22.0), [360.0, 300.0], 0.0, [205.0, 205.0, 200.0]);
    coin.shading_per_px = [0.004, -0.004];
    let pencil = Shape::Polygon(vec![
        [-90.0, -7.0],
        [75.0, -7.0],
        [100.0, 0.0],
        [75.0, 7.0],
        [-90.0, 7.0],
    ]);
    Scene {
        name: "desk",
        surface: Surface::Wood {
            light: [176.0, 128.0, 82.0],
            dark: [118.0, 78.0, 46.0],
            grain_px: 23.0,
        },
        light: Light {
            gradient_per_px: [-0.0007, -0.0006],
            hotspot_px: [150.0, 100.0],
            hotspot_radius_px: 250.0,
            hotspot_gain: 0.25,
            vignette: 0.35,
        },
        shadow: Some(Shadow {
            offset_px: [7.0, 6.0],
            softness_px: 5.0,
            strength: 0.35,
        }),
        parts: vec![
            part(pencil, [215.0, 145.0], 20.0, [232.0, 192.0, 44.0]),
            part(disc(0.0, 0.0, 30.0), [470.0, 125.0], 0.0, [28.0, 36.0, 72.0]),
            // Luminance 0.299 R + 0.587 G + 0.114 B: 123 against the wood's 118 to 140.
            part(
                l_shape(90.0, 70.0, 26.0),
                [180.0, 335.0],
                -10.0,
                [70.0, 150.0, 115.0],
            ),
            coin,
            part(
                rounded_rect(36.0, 78.0, 8.0),
                [515.0, 335.0],
                15.0,
                [182.0, 42.0, 40.0],
            ),
        ],
        noise_sigma: NOISE_SIGMA,
        seed: 101,
        background_seed: None,
    }
}

/// A back-lit plate (bright, slightly brighter in the middle) inside a dark frame, with six dark
/// parts on it: a washer, a hex nut, a slotted plate, an L-bracket, a bar with two holes and a
/// notched disc.
fn backlit_plate() -> Scene {
    let dark = [36.0, 36.0, 40.0];
    Scene {
        name: "backlit_plate",
        surface: Surface::Plate {
            frame: [20.0, 20.0, 23.0],
            plate: [236.0, 236.0, 230.0],
            rect_px: [80.0, 50.0, 560.0, 430.0],
            corner_px: 20.0,
        },
        light: Light {
            gradient_per_px: [0.0002, 0.0],
            hotspot_px: [320.0, 240.0],
            hotspot_radius_px: 300.0,
            hotspot_gain: 0.06,
            vignette: 0.15,
        },
        shadow: None,
        parts: vec![
            part(ring(30.0, 13.0), [190.0, 140.0], 0.0, dark),
            part(hex_nut(32.0, 14.0), [320.0, 140.0], 10.0, dark),
            part(slotted_plate(110.0, 50.0, 12.0), [460.0, 150.0], 10.0, dark),
            part(l_shape(100.0, 80.0, 28.0), [185.0, 320.0], -15.0, dark),
            part(bar_with_holes(120.0, 28.0), [330.0, 330.0], 30.0, dark),
            part(notched_disc(34.0, 16.0, 18.0), [465.0, 325.0], 0.0, dark),
        ],
        noise_sigma: NOISE_SIGMA,
        seed: 102,
        background_seed: None,
    }
}

/// Twenty-four coins (copper, brass and silver; radii 14 to 23 px, domed) on blue cloth: on a
/// jittered 6 x 4 grid, two pairs 3 px apart and two touching pairs of unequal coins (labelled
/// separately); soft shadows.
fn coins_cloth() -> Scene {
    const COPPER: [f64; 3] = [184.0, 115.0, 70.0];
    const BRASS: [f64; 3] = [212.0, 175.0, 80.0];
    const SILVER: [f64; 3] = [200.0, 200.0, 205.0];
    let radii = [23.0, 17.0, 20.0, 14.0];
    let metals = [COPPER, BRASS, SILVER];
    let mut rng = SplitMix64(7);
    let mut coins: Vec<([f64; 2], f64, [f64; 3])> = Vec::new();
    for row in 0..4 {
        for column in 0..6 {
            let k = row * 6 + column;
            let jitter = [24.0 * rng.uniform() - 12.0, 24.0 * rng.uniform() - 12.0];
            let centre = [
                95.0 + 90.0 * column as f64 + jitter[0],
                90.0 + 100.0 * row as f64 + jitter[1],
            ];
            coins.push((centre, radii[(k * 7 + row) % 4], metals[(k + row) % 3]));
        }
    }
    // Touching pairs of unequal coins: the left one moved against its right neighbour.
    for (left, right) in [(7, 8), (15, 16)] {
        let (centre, r, _) = coins[right];
        coins[left].1 = if r > 18.0 { 14.0 } else { 23.0 };
        coins[left].0 = [centre[0] - r - coins[left].1, centre[1]];
    }
    // Close pairs: 3 px apart.
    for (left, right) in [(2, 3), (19, 20)] {
        let (centre, r, _) = coins[right];
        coins[left].0 = [centre[0] - r - coins[left].1 - 3.0, centre[1]];
    }
    let parts = coins
        .into_iter()
        .map(|(centre, r, metal)| Part {
            shading_per_px: [0.006 * 20.0 / r, -0.006 * 20.0 / r],
            ..part(disc(0.0, 0.0, r), centre, 0.0, metal)
        })
        .collect();
    Scene {
        name: "coins_cloth",
        surface: Surface::Cloth {
            colour: [70.0, 86.0, 124.0],
            thread_px: 4.0,
        },
        light: Light {
            gradient_per_px: [0.0005, 0.0003],
            hotspot_px: [400.0, 200.0],
            hotspot_radius_px: 300.0,
            hotspot_gain: 0.2,
            vignette: 0.3,
        },
        shadow: Some(Shadow {
            offset_px: [3.0, 3.0],
            softness_px: 3.0,
            strength: 0.3,
        }),
        parts,
        noise_sigma: NOISE_SIGMA,
        seed: 103,
        background_seed: None,
    }
}

/// A grey tote on a dark floor, its bright rim inside the picture and its floor darkening towards
/// the walls, holding five parts: a blue block, an orange T, a dark U-bracket, a white notched disc
/// (as bright as the rim) and a steel hex nut a little brighter than the tote's floor. A fixed
/// cell: it has the empty tote as `background.png`.
fn tote() -> Scene {
    Scene {
        name: "tote",
        surface: Surface::Tote {
            floor: [78.0, 74.0, 68.0],
            rim: [210.0, 212.0, 208.0],
            inside: [128.0, 131.0, 135.0],
            rect_px: [40.0, 30.0, 600.0, 450.0],
            corner_px: 30.0,
            rim_px: 18.0,
            wall_px: 45.0,
        },
        light: Light {
            gradient_per_px: [0.0, 0.0004],
            hotspot_px: [320.0, 60.0],
            hotspot_radius_px: 350.0,
            hotspot_gain: 0.2,
            vignette: 0.3,
        },
        shadow: Some(Shadow {
            offset_px: [4.0, 5.0],
            softness_px: 4.0,
            strength: 0.3,
        }),
        parts: vec![
            part(
                rounded_rect(100.0, 60.0, 10.0),
                [185.0, 150.0],
                20.0,
                [40.0, 90.0, 190.0],
            ),
            part(
                t_shape(100.0, 90.0, 28.0),
                [410.0, 150.0],
                0.0,
                [230.0, 120.0, 30.0],
            ),
            part(
                u_bracket(90.0, 70.0, 22.0),
                [195.0, 320.0],
                0.0,
                [55.0, 58.0, 62.0],
            ),
            part(
                notched_disc(35.0, 16.0, 16.0),
                [335.0, 310.0],
                180.0,
                [226.0, 226.0, 221.0],
            ),
            part(hex_nut(30.0, 12.0), [470.0, 330.0], 0.0, [170.0, 172.0, 178.0]),
        ],
        noise_sigma: NOISE_SIGMA,
        seed: 104,
        background_seed: Some(204),
    }
}

/// The speed benchmark's input: ten separated tool-like parts (40 to 120 px across) on an unevenly
/// lit laminate table, in two rows of five: a steel bar, a blue L, a brass disc, a black ring, a
/// silver wrench, a hex nut, a red bar with holes, a green T, an orange notched triangle and a white
/// U-bracket; soft shadows.
fn ten_objects() -> Scene {
    Scene {
        name: "ten_objects",
        surface: Surface::Laminate {
            colour: [178.0, 172.0, 162.0],
        },
        light: Light {
            gradient_per_px: [-0.0007, 0.0005],
            hotspot_px: [480.0, 120.0],
            hotspot_radius_px: 260.0,
            hotspot_gain: 0.3,
            vignette: 0.35,
        },
        shadow: Some(Shadow {
            offset_px: [5.0, 5.0],
            softness_px: 4.0,
            strength: 0.3,
        }),
        parts: vec![
            part(
                rect(-45.0, -20.0, 45.0, 20.0),
                [85.0, 135.0],
                15.0,
                [70.0, 72.0, 78.0],
            ),
            part(
                l_shape(80.0, 70.0, 24.0),
                [205.0, 130.0],
                -10.0,
                [50.0, 80.0, 170.0],
            ),
            part(disc(0.0, 0.0, 30.0), [322.0, 135.0], 0.0, [200.0, 160.0, 70.0]),
            part(ring(34.0, 16.0), [440.0, 130.0], 0.0, [30.0, 30.0, 32.0]),
            part(wrench(120.0), [565.0, 140.0], 70.0, [190.0, 192.0, 196.0]),
            part(hex_nut(28.0, 11.0), [85.0, 345.0], 0.0, [150.0, 152.0, 158.0]),
            part(
                bar_with_holes(110.0, 26.0),
                [205.0, 345.0],
                -35.0,
                [180.0, 40.0, 35.0],
            ),
            part(
                t_shape(90.0, 80.0, 24.0),
                [325.0, 340.0],
                0.0,
                [40.0, 130.0, 70.0],
            ),
            part(notched_triangle(90.0), [445.0, 345.0], 0.0, [220.0, 110.0, 30.0]),
            part(
                u_bracket(80.0, 70.0, 20.0),
                [565.0, 340.0],
                0.0,
                [230.0, 230.0, 225.0],
            ),
        ],
        noise_sigma: NOISE_SIGMA,
        seed: 105,
        background_seed: None,
    }
}

/// A fixed cell with a reference picture: a green cutting mat with a 40 px grid, lit from the right,
/// and six parts casting hard shadows to the lower left: a dark block (its shadow nearly its own
/// colour), a green notched disc close to the mat's colour, a white L, an orange ring, a blue hex
/// nut and a silver wrench.
fn reference_cell() -> Scene {
    Scene {
        name: "reference_cell",
        surface: Surface::Mat {
            colour: [55.0, 105.0, 80.0],
            line: [88.0, 142.0, 112.0],
            grid_px: 40.0,
        },
        light: Light {
            gradient_per_px: [0.0009, 0.0],
            hotspot_px: [600.0, 240.0],
            hotspot_radius_px: 300.0,
            hotspot_gain: 0.2,
            vignette: 0.25,
        },
        shadow: Some(Shadow {
            offset_px: [-10.0, 8.0],
            softness_px: 1.0,
            strength: 0.5,
        }),
        parts: vec![
            part(
                rect(-50.0, -30.0, 50.0, 30.0),
                [165.0, 140.0],
                5.0,
                [45.0, 48.0, 52.0],
            ),
            part(
                notched_disc(35.0, 16.0, 18.0),
                [330.0, 135.0],
                90.0,
                [75.0, 128.0, 98.0],
            ),
            part(
                l_shape(90.0, 80.0, 26.0),
                [485.0, 140.0],
                0.0,
                [230.0, 228.0, 220.0],
            ),
            part(ring(34.0, 15.0), [170.0, 340.0], 0.0, [225.0, 120.0, 40.0]),
            part(hex_nut(32.0, 13.0), [330.0, 340.0], 0.0, [40.0, 70.0, 160.0]),
            part(wrench(120.0), [490.0, 340.0], 20.0, [190.0, 190.0, 195.0]),
        ],
        noise_sigma: NOISE_SIGMA,
        seed: 106,
        background_seed: Some(206),
    }
}
