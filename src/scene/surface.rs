//! Object pixels of a colour photo without a reference: everything that differs, in either polarity or
//! in colour, from a model of the support surface built at a scale larger than the objects.
//!
//! The model (per channel R, G, B of the picture after the Gaussian low-pass):
//! 1. the picture is averaged over square cells of c px (c ~ shorter side / 64: 8 px at 640 x 480),
//!    which takes the grain out (a cell mean of 64 pixels has 1/8 of the pixel noise);
//! 2. the cell grid is closed, then opened ([`morphology::close_then_open`]) with a square window of
//!    side S = `surface_scale_px` (default: half the shorter side; a quarter let a drawn desk's
//!    wood grain and real desks' larger parts through): dark, then bright, parts that the window
//!    does not fit in (objects narrower than S) are replaced by the surface around them, while the
//!    surface's own slow changes (uneven light, vignetting) and its large flat regions (a back-lit
//!    plate in a dark frame, with its straight edges and corners) stay. A median of the same
//!    window would round the plate's corners off and let an object through wherever objects cover
//!    half the window. Closing first bridges bright parts spaced closer than S (coins on cloth);
//!    so the dual (opening first) and the alternating sequential filter are computed too, and the
//!    one the picture fits best is kept ([`choose_morphology`]). Cells within the noise
//!    threshold of it that are no bump over their neighbours keep their own mean (they follow a
//!    curved surface the morphology shaves flat); from them the adoption grows, front by front, to
//!    the cells that continue the line through two adopted cells beyond them (a hot spot's dome,
//!    from its rim inwards); the others are filled in from the adopted ones, front by front, and
//!    then relaxed towards their harmonic interpolation (which continues a gradient of the light);
//! 3. the surface colour at a pixel is not one value but the box spanned by the four cells around it
//!    (per channel, min and max of the 2 x 2 cell values that bilinear interpolation would blend).
//!    Where the surface is smooth the box is a fraction of a grey level wide; across the plate's
//!    step edge it spans both sides, so the blurred edge pixels lie inside it: no bright or dark seam
//!    along the surface's own edges, without eroding the objects.
//!
//! The residual of a pixel is its Euclidean RGB distance D to that box (grey levels), so darker,
//! lighter and differently coloured objects all count, and a red part of the table's luminance is
//! as visible as a black one. The noise is the image's own: sigma = the MAD-sigma of the signed
//! residual against the bilinear model ([`noise`]), pooled over the channels, first over all pixels
//! and then again with the pixels found to be object left out; the adoption's threshold (2.) takes
//! it against the plain cell means instead, before there is a model. A pixel is object when
//! D > T = max([`MIN_DIFFERENCE_GREY`], [`NOISE_SIGMAS`] sigma) (for Gaussian noise D^2 / sigma^2
//! is chi-square with 3 degrees of freedom: P(D > 4.5 sigma) = 2.6e-4).
//!
//! Edges ([`classify`]): the low-pass (and the lens) spread a step over a few pixels, and "differs
//! by more than T" would put a high-contrast object's outline where the step has risen by T, ~2-3 px
//! outside the true edge (a 35 px disc would come out 38 px). Near the surface (some pixel within
//! k = ceil(2 sqrt(sigma^2 + 1)) px has D <= T) a pixel is object only if D >= half the largest D
//! within k px: the 50 % point of the blurred step, where the edge is. Inside an object (no surface
//! within k px) the plain test holds, so a bright label on a dark part does not cut the part.
//! A 3 x 3 binary opening then removes the isolated specks and one- or two-pixel lines left by
//! noise, and a closing of radius [`CLOSE_RADIUS_PX`] rejoins the pieces of a part whose contrast
//! is near the threshold.
//!
//! Texture ([`texture_threshold`]): where the table's own pattern (wood grain) lies above the noise
//! threshold all over the picture, Otsu's split of the residuals, between texture and objects, is
//! the threshold instead; a split whose lower class sits in a few places only is faint parts, not
//! texture, and is not used.
//!
//! Not here: components, holes, border clearing and `min_area_px` (the objects stage owns them).
//!
//! Cost (640 x 480, release): three blurs, one pass for the cell means, a grid morphology on
//! 80 x 60 cells, two residual passes and the opening: see [`surface_mask`]'s doc for the figure.

use super::morphology;
use super::noise::{ResidualHistogram, RobustScale};
use crate::error::Warning;
use crate::mask::Mask;
use crate::mask::blur::gaussian_blur;
use crate::params::PlanParams;
use image::{GrayImage, RgbImage};

/// Smallest RGB distance (Euclidean, grey levels) counted as a difference, whatever the noise: in a
/// synthetic or very clean picture the noise estimate is ~0 and anything would count.
pub const MIN_DIFFERENCE_GREY: f64 = 8.0;

/// Noise multiples a residual must exceed to be object.
pub const NOISE_SIGMAS: f64 = 4.5;

/// The adoption tolerance in thresholds of the noise about the plain cell means: a cell whose mean
/// is within it of the morphological model, and is no bump of more than it over the cells on both
/// sides of it, is taken as surface and keeps its own mean: the mean follows a curved surface
/// where the opening shaves it flat (the shave grows as curvature times (S/2)^2). Cells shaved by
/// more are adopted by the growth ([`GROWTH_SHARE`]) or filled in from the adopted ones; a larger
/// tolerance would swallow faint objects on textured tables (the desk test's ring and pencil at
/// 1.5, when the noise was taken about the morphology).
pub const ADOPT_THRESHOLDS: f64 = 1.0;

/// Share of the adoption tolerance within which a cell's mean must continue the line through the
/// two adopted cells beyond it for the growth to adopt it ([`SurfaceModel::grow`]). On the drawn
/// scenes 1/4 to 1/2 serve: at 3/4 the growth crept into the grey wrench and the desk's red lighter
/// through their partly covered cells (precision 0.75 and recall 0.80 again), at 1/8 it stopped
/// short of surface that the morphology had shaved (false blocks: the back-lit plate's precision
/// 0.75, ten_objects' 0.67).
pub const GROWTH_SHARE: f64 = 1.0 / 3.0;

/// Sweeps of over-relaxation after each fill (80 x 60 cells at 640 x 480: a few hundred
/// microseconds).
pub const RELAX_SWEEPS: usize = 30;

/// Radius of the binary closing that ends the mask, px: rejoins the pieces of a part whose
/// contrast is near the threshold (a grey wrench on a grey table) across gaps of up to 4 px.
pub const CLOSE_RADIUS_PX: usize = 2;

/// Fraction of the picture above which the result is reported as doubtful (`surface_unclear`).
pub const MAX_OBJECT_FRACTION: f64 = 0.5;

/// What the surface and reference segmentations need from the parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceSettings {
    /// Standard deviation of the Gaussian low-pass applied to each channel first, px (0 = none).
    pub blur_sigma_px: f64,
    /// Side of the square window of the surface model, px: parts narrower than it are objects,
    /// wider ones surface. `None`: half the image's shorter side.
    pub surface_scale_px: Option<f64>,
}

impl From<&PlanParams> for SurfaceSettings {
    fn from(params: &PlanParams) -> Self {
        Self {
            blur_sigma_px: params.blur_sigma,
            surface_scale_px: params.surface_scale_px,
        }
    }
}

impl Default for SurfaceSettings {
    fn default() -> Self {
        Self::from(&PlanParams::default())
    }
}

/// A binary object mask and the figures it was thresholded with.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceOutcome {
    /// 1 = object pixel, at the picture's size.
    pub mask: Mask,
    /// The pooled robust noise sigma of the residual, grey levels.
    pub noise: f64,
    /// The RGB distance a pixel had to exceed, grey levels.
    pub threshold: f64,
    pub warnings: Vec<Warning>,
}

/// The three channels of `rgb`, each low-passed with `sigma_px`.
pub(crate) fn blurred_planes(rgb: &RgbImage, sigma_px: f64) -> [GrayImage; 3] {
    let (w, h) = rgb.dimensions();
    let mut planes: [Vec<u8>; 3] = std::array::from_fn(|_| Vec::with_capacity(w as usize * h as usize));
    for px in rgb.as_raw().chunks_exact(3) {
        for (plane, &v) in planes.iter_mut().zip(px) {
            plane.push(v);
        }
    }
    planes.map(|p| {
        let plane = GrayImage::from_raw(w, h, p).unwrap_or_else(|| GrayImage::new(w, h));
        gaussian_blur(&plane, sigma_px)
    })
}

/// The residual level that separates the surface's texture from objects: Otsu's split of the
/// residual distances (one grey level per bin), used only when what lies between the noise
/// threshold `noise_threshold` and the split is texture. On a plain table the split falls inside
/// the objects' own range (faint parts below it, contrasted ones above), so it is used only when
/// the classes below and above it are well apart (their means at least twice the lower one) and
/// the pixels between the two levels are spread over the picture as a texture is: present (at
/// least [`TEXTURE_BLOCK_SHARE`] of a block's pixels) in more than [`TEXTURE_SPREAD`] of its
/// [`TEXTURE_BLOCK_PX`]-square blocks. Faint parts sit in a few places; wood grain is everywhere.
pub(crate) fn texture_threshold(distances_sq: &[f32], width: usize, noise_threshold: f64) -> f64 {
    let mut histogram = [0u64; 256];
    for &d2 in distances_sq {
        histogram[(d2.max(0.0).sqrt() as usize).min(255)] += 1;
    }
    let level = match crate::mask::otsu::otsu_split(&histogram) {
        Some(split) if split.high_mean >= 2.0 * split.low_mean.max(1.0) => split.level as f64 + 0.5,
        _ => return 0.0,
    };
    if level <= noise_threshold || width == 0 {
        return 0.0;
    }
    let (low, high) = ((noise_threshold * noise_threshold) as f32, (level * level) as f32);
    let height = distances_sq.len() / width;
    let b = TEXTURE_BLOCK_PX;
    let (bw, bh) = (width.div_ceil(b), height.div_ceil(b));
    let mut between = vec![0u32; bw * bh];
    let mut pixels = vec![0u32; bw * bh];
    for (y, row) in distances_sq.chunks_exact(width).enumerate() {
        let base = (y / b) * bw;
        for (x, &d2) in row.iter().enumerate() {
            pixels[base + x / b] += 1;
            between[base + x / b] += u32::from(d2 > low && d2 <= high);
        }
    }
    let textured = between
        .iter()
        .zip(&pixels)
        .filter(|&(&n, &all)| f64::from(n) >= TEXTURE_BLOCK_SHARE * f64::from(all))
        .count();
    if textured as f64 > TEXTURE_SPREAD * (bw * bh) as f64 {
        level
    } else {
        0.0
    }
}

/// Side of the blocks over which the texture's spread is counted, px.
pub const TEXTURE_BLOCK_PX: usize = 16;

/// Share of a block's pixels between the noise threshold and Otsu's split for the block to count as
/// textured.
pub const TEXTURE_BLOCK_SHARE: f64 = 0.05;

/// Share of the blocks that must be textured for the split to be the surface's texture.
pub const TEXTURE_SPREAD: f64 = 1.0 / 3.0;

/// The noise threshold from a pooled robust sigma.
pub(crate) fn threshold_for(noise: f64) -> f64 {
    (NOISE_SIGMAS * noise).max(MIN_DIFFERENCE_GREY)
}

/// sqrt of the mean of the channels' variances.
pub(crate) fn pooled(scales: &[RobustScale; 3]) -> f64 {
    (scales.iter().map(|s| s.sigma * s.sigma).sum::<f64>() / 3.0).sqrt()
}

/// The warning for a mask that covers most of the picture, if it does.
pub(crate) fn coverage_warning(mask: &Mask, what: &str) -> Option<Warning> {
    let total = mask.width() as f64 * mask.height() as f64;
    let fraction = mask.count() as f64 / total.max(1.0);
    (fraction > MAX_OBJECT_FRACTION).then(|| {
        Warning::new(
            "surface_unclear",
            format!(
                "{:.0} % of the picture differs from {what}: the objects may be wider than the \
                 surface scale, or the surface is not what the picture mostly shows",
                100.0 * fraction
            ),
        )
    })
}

/// A grid morphology: (grid, width, height, radius in cells) to the filtered grid.
type GridFilter = fn(&[f32], usize, usize, usize) -> Vec<f32>;

/// The coarse surface model: per channel, one value per cell of `cell_px` px.
struct SurfaceModel {
    cell_px: usize,
    grid_w: usize,
    grid_h: usize,
    values: [Vec<f32>; 3],
    /// The plain cell means the values were made from.
    means: [Vec<f32>; 3],
}

impl SurfaceModel {
    fn build(planes: &[GrayImage; 3], cell_px: usize, radius_cells: usize) -> Self {
        let (w, h) = (planes[0].width() as usize, planes[0].height() as usize);
        let grid_w = w.div_ceil(cell_px);
        let grid_h = h.div_ceil(cell_px);
        let means: [Vec<f32>; 3] =
            std::array::from_fn(|c| cell_means(planes[c].as_raw(), w, h, cell_px, grid_w, grid_h));
        let values =
            std::array::from_fn(|c| morphology::close_then_open(&means[c], grid_w, grid_h, radius_cells));
        Self {
            cell_px,
            grid_w,
            grid_h,
            values,
            means,
        }
    }

    /// Cells whose own mean is within `tolerance` (RGB distance) of the morphological model, and
    /// that are no bump of more than `tolerance` over their neighbours ([`Self::bumps_sq`]), take
    /// their mean: they are surface, and the mean follows a curved surface where the grid
    /// morphology shaves it flat. The bump test is for faint parts the morphology keeps: where the
    /// light changes across the window by more than a part's contrast, a window beside the part
    /// fits under it, and the grey wrench on the flank of ten_objects' hot spot kept its cells'
    /// means (within a few grey) in the model. The adopted set then grows ([`Self::grow`]) within
    /// [`GROWTH_SHARE`] of the tolerance (a hot spot shaved by more than the tolerance, adopted
    /// from its rim inwards), and the other cells (objects, and surface the growth did not reach)
    /// are filled from the adopted ones ([`Self::fill_from`]); the cells the bump test alone
    /// turned away are adopted if their mean is within `tolerance` of that fill, and the fill is
    /// redone.
    fn adopt_surface_cells(&mut self, tolerance: f64) {
        let limit = (tolerance * tolerance) as f32;
        let cells = self.grid_w * self.grid_h;
        let near = self.within(limit);
        let bumps_sq = self.bumps_sq();
        let mut adopted: Vec<bool> = near
            .iter()
            .zip(&bumps_sq)
            .map(|(&near, &bump_sq)| near && bump_sq <= limit)
            .collect();
        if !adopted.iter().any(|&a| a) {
            return;
        }
        self.grow(&mut adopted, GROWTH_SHARE * tolerance);
        self.take_means(&adopted);
        self.fill_from(&adopted);
        // A second look at the cells the bump test turned away, against the filled surface: a hole
        // in a part (the black ring's on ten_objects) is a bump over the part around it, and the
        // growth does not cross the part to it; the fill from the surface outside it is within the
        // tolerance of the hole's cells, not of a faint part's.
        let filled = self.within(limit);
        let again: Vec<bool> = (0..cells)
            .map(|cell| adopted[cell] || (near[cell] && filled[cell]))
            .collect();
        if again != adopted {
            self.take_means(&again);
            self.fill_from(&again);
        }
    }

    /// Per cell, whether its mean is within the squared RGB distance `limit_sq` of its value.
    fn within(&self, limit_sq: f32) -> Vec<bool> {
        (0..self.grid_w * self.grid_h)
            .map(|cell| {
                let d2: f32 = (0..3)
                    .map(|c| (self.means[c][cell] - self.values[c][cell]).powi(2))
                    .sum();
                d2 <= limit_sq
            })
            .collect()
    }

    /// The `adopted` cells' values become their means.
    fn take_means(&mut self, adopted: &[bool]) {
        for (cell, _) in adopted.iter().enumerate().filter(|(_, a)| **a) {
            for c in 0..3 {
                self.values[c][cell] = self.means[c][cell];
            }
        }
    }

    /// Per cell, the squared height of the bump its mean makes over its neighbours: on each of the
    /// four lines through the cell (the row, the column and the two diagonals) and in each channel,
    /// where the mean lies above both neighbours on the line or below both, the smaller of the two
    /// differences, else 0; summed over the channels, the largest over the lines. A part covers a
    /// line of cells and the cells on either side of it differ the same way; a step of the
    /// surface (the plate's edge, blurred into the cells beside it) rises on one side only, and a
    /// smooth surface's bumps are its curvature over one cell, a fraction of a grey level.
    fn bumps_sq(&self) -> Vec<f32> {
        let (gw, gh) = (self.grid_w, self.grid_h);
        let lines: [(isize, isize); 4] = [(1, 0), (0, 1), (1, 1), (1, -1)];
        (0..gw * gh)
            .map(|cell| {
                let (x, y) = ((cell % gw) as isize, (cell / gw) as isize);
                let inside =
                    |x: isize, y: isize| (0..gw as isize).contains(&x) && (0..gh as isize).contains(&y);
                lines
                    .iter()
                    .filter(|&&(dx, dy)| inside(x - dx, y - dy) && inside(x + dx, y + dy))
                    .map(|&(dx, dy)| {
                        let before = (y - dy) as usize * gw + (x - dx) as usize;
                        let after = (y + dy) as usize * gw + (x + dx) as usize;
                        self.means
                            .iter()
                            .map(|m| {
                                let (a, b) = (m[cell] - m[before], m[cell] - m[after]);
                                if a * b > 0.0 {
                                    a.abs().min(b.abs()).powi(2)
                                } else {
                                    0.0
                                }
                            })
                            .sum::<f32>()
                    })
                    .fold(0.0, f32::max)
            })
            .collect()
    }

    /// Adds to `adopted`, front by front until none joins, the cells whose mean is within
    /// `tolerance` (RGB distance) of the line through two adopted cells beyond them, 2 a - b for
    /// the neighbour a and the next cell b in any of the eight directions: a linear continuation
    /// follows a hot spot's dome or a vignette (its error is the curvature over two cells), where
    /// the harmonic fill of a region, which has no maximum inside it, sat 12 grey under a hot
    /// spot. A part's partly covered cells leave the line by their coverage times the contrast.
    fn grow(&self, adopted: &mut [bool], tolerance: f64) {
        let limit = (tolerance * tolerance) as f32;
        let (gw, gh) = (self.grid_w as isize, self.grid_h as isize);
        let directions: [(isize, isize); 8] = [
            (1, 0),
            (-1, 0),
            (0, 1),
            (0, -1),
            (1, 1),
            (1, -1),
            (-1, 1),
            (-1, -1),
        ];
        let mut open: Vec<usize> = (0..adopted.len()).filter(|&c| !adopted[c]).collect();
        loop {
            let joining: Vec<usize> = open
                .iter()
                .copied()
                .filter(|&cell| {
                    let (x, y) = ((cell as isize) % gw, (cell as isize) / gw);
                    directions.iter().any(|&(dx, dy)| {
                        let (bx, by) = (x + 2 * dx, y + 2 * dy);
                        if !(0..gw).contains(&bx) || !(0..gh).contains(&by) {
                            return false;
                        }
                        let a = ((y + dy) * gw + x + dx) as usize;
                        let b = (by * gw + bx) as usize;
                        adopted[a]
                            && adopted[b]
                            && self
                                .means
                                .iter()
                                .map(|m| (m[cell] - (2.0 * m[a] - m[b])).powi(2))
                                .sum::<f32>()
                                <= limit
                    })
                })
                .collect();
            if joining.is_empty() {
                break;
            }
            for &cell in &joining {
                adopted[cell] = true;
            }
            open.retain(|&cell| !adopted[cell]);
        }
    }

    /// Cells not `known` take, front by front, the mean of their known 8-neighbours (onion-peel
    /// filling: each front from the one before, so values spread inwards from the surface), then
    /// are relaxed towards the harmonic interpolation of the known cells ([`Self::relax`]).
    fn fill_from(&mut self, known: &[bool]) {
        let (gw, gh) = (self.grid_w, self.grid_h);
        let fixed = known;
        let mut known = known.to_vec();
        let mut front: Vec<(usize, [f32; 3])> = Vec::new();
        loop {
            front.clear();
            for y in 0..gh {
                for x in 0..gw {
                    let cell = y * gw + x;
                    if known[cell] {
                        continue;
                    }
                    let (mut sum, mut n) = ([0.0f32; 3], 0.0f32);
                    for ny in y.saturating_sub(1)..=(y + 1).min(gh - 1) {
                        for nx in x.saturating_sub(1)..=(x + 1).min(gw - 1) {
                            let neighbour = ny * gw + nx;
                            if known[neighbour] {
                                for (s, values) in sum.iter_mut().zip(&self.values) {
                                    *s += values[neighbour];
                                }
                                n += 1.0;
                            }
                        }
                    }
                    if n > 0.0 {
                        front.push((cell, sum.map(|s| s / n)));
                    }
                }
            }
            if front.is_empty() {
                break;
            }
            for &(cell, value) in &front {
                for (values, v) in self.values.iter_mut().zip(value) {
                    values[cell] = v;
                }
                known[cell] = true;
            }
        }
        self.relax(fixed, RELAX_SWEEPS);
    }

    /// Successive over-relaxation of the cells not `fixed` towards the harmonic interpolation of
    /// the fixed ones (each the mean of its 4-neighbours in the grid): unlike the onion peel, it
    /// continues a linear gradient of the light across a filled region.
    fn relax(&mut self, fixed: &[bool], sweeps: usize) {
        const OMEGA: f32 = 1.8;
        let (gw, gh) = (self.grid_w, self.grid_h);
        let free: Vec<usize> = (0..gw * gh).filter(|&c| !fixed[c]).collect();
        if free.is_empty() {
            return;
        }
        for _ in 0..sweeps {
            for &cell in &free {
                let (x, y) = (cell % gw, cell / gw);
                let mut neighbours = [usize::MAX; 4];
                let mut n = 0;
                if x > 0 {
                    neighbours[n] = cell - 1;
                    n += 1;
                }
                if x + 1 < gw {
                    neighbours[n] = cell + 1;
                    n += 1;
                }
                if y > 0 {
                    neighbours[n] = cell - gw;
                    n += 1;
                }
                if y + 1 < gh {
                    neighbours[n] = cell + gw;
                    n += 1;
                }
                for values in self.values.iter_mut() {
                    let mean = neighbours[..n].iter().map(|&i| values[i]).sum::<f32>() / n as f32;
                    values[cell] += OMEGA * (mean - values[cell]);
                }
            }
        }
    }

    /// Each cell's value becomes the mean of its pixels outside `excluded`, where at least a quarter
    /// of them are; the other cells keep their value.
    fn refit(&mut self, planes: &[GrayImage; 3], excluded: &Mask) {
        let (w, h) = (planes[0].width() as usize, planes[0].height() as usize);
        let (c, gw) = (self.cell_px, self.grid_w);
        let cells = gw * self.grid_h;
        let mut sums = vec![[0u32; 3]; cells];
        let mut counts = vec![0u32; cells];
        let mut totals = vec![0u32; cells];
        let skip = excluded.as_bytes();
        for y in 0..h {
            let base = (y / c) * gw;
            for x in 0..w {
                let cell = base + x / c;
                totals[cell] += 1;
                let i = y * w + x;
                if skip[i] != 0 {
                    continue;
                }
                counts[cell] += 1;
                for (s, p) in sums[cell].iter_mut().zip(planes) {
                    *s += p.as_raw()[i] as u32;
                }
            }
        }
        for cell in 0..cells {
            if counts[cell] * 4 >= totals[cell] && counts[cell] > 0 {
                for (values, &sum) in self.values.iter_mut().zip(&sums[cell]) {
                    values[cell] = sum as f32 / counts[cell] as f32;
                }
            }
        }
    }

    /// For each pixel column (or row): the lower cell index, the upper one and the weight of the
    /// upper, so that cell centres ((i + 1/2) c) interpolate the pixel centre (x + 1/2).
    fn axis(&self, n_px: usize, n_cells: usize) -> Vec<(usize, usize, f32)> {
        let c = self.cell_px as f32;
        (0..n_px)
            .map(|x| {
                let u = ((x as f32 + 0.5) / c - 0.5).max(0.0);
                let i0 = (u.floor() as usize).min(n_cells - 1);
                let i1 = (i0 + 1).min(n_cells - 1);
                (i0, i1, (u - i0 as f32).clamp(0.0, 1.0))
            })
            .collect()
    }
}

/// Mean of each `cell_px` square of `plane` (the last row and column of cells may be smaller).
fn cell_means(plane: &[u8], w: usize, h: usize, cell_px: usize, grid_w: usize, grid_h: usize) -> Vec<f32> {
    let mut sums = vec![0u32; grid_w * grid_h];
    let mut counts = vec![0u32; grid_w * grid_h];
    for y in 0..h {
        let row = &plane[y * w..(y + 1) * w];
        let base = (y / cell_px) * grid_w;
        for (gx, chunk) in row.chunks(cell_px).enumerate() {
            sums[base + gx] += chunk.iter().map(|&v| v as u32).sum::<u32>();
            counts[base + gx] += chunk.len() as u32;
        }
    }
    sums.iter()
        .zip(&counts)
        .map(|(&s, &n)| s as f32 / n.max(1) as f32)
        .collect()
}

/// The object mask of `rgb` against its own surface (module doc).
///
/// Cost: see the report figures in `surface_mask_instructions` (callgrind, release).
pub fn surface_mask(rgb: &RgbImage, settings: &SurfaceSettings) -> SurfaceOutcome {
    let (width, height) = rgb.dimensions();
    let (w, h) = (width as usize, height as usize);
    let mut warnings = Vec::new();
    if w == 0 || h == 0 {
        return SurfaceOutcome {
            mask: Mask::new(width, height),
            noise: 0.0,
            threshold: MIN_DIFFERENCE_GREY,
            warnings,
        };
    }
    let shorter = w.min(h) as f64;
    let scale_px = settings.surface_scale_px.unwrap_or(shorter / 2.0).max(1.0);
    // ~64 cells across the shorter side, and at least 3 cells per window side so the window is a
    // window and not a single cell.
    let cell_px = ((shorter / 64.0).round() as usize)
        .clamp(1, 32)
        .min(((scale_px / 3.0) as usize).max(1));
    let radius_cells = (((scale_px / cell_px as f64) - 1.0) / 2.0).round().max(1.0) as usize;
    let edge_radius = edge_radius_px(settings.blur_sigma_px);
    let planes = blurred_planes(rgb, settings.blur_sigma_px);
    let mut model = SurfaceModel::build(&planes, cell_px, radius_cells);
    let columns = model.axis(w, model.grid_w);
    let rows = model.axis(h, model.grid_h);

    // The adoption's tolerance from the noise about the plain cell means, which no model error
    // inflates: about the morphology the MAD took in the parts it kept or shaved and the hot spot's
    // top (4.5 grey on ten_objects against 1.1, 8.8 on the desk against 3.0), and a tolerance of
    // 20 or 39 grey adopted the grey wrench and the desk's red lighter as surface.
    let about_means = residual_scales(&planes, &model.means, model.grid_w, &columns, &rows, None);
    choose_morphology(&mut model, &planes, &columns, &rows, radius_cells);
    model.adopt_surface_cells(ADOPT_THRESHOLDS * threshold_for(pooled(&about_means)));
    // First pass: noise over all pixels; the model is shifted by the residual's median (the grid
    // morphology is biased by the grain it did not average out) before the boxes are taken.
    let first = residual_scales(&planes, &model.values, model.grid_w, &columns, &rows, None);
    recentre(&mut model, &first);
    let distances = box_distances_sq(&planes, &model, &columns, &rows);
    // Only the pixels to leave out of the re-fit: dilated by the edge radius below, so the plain
    // threshold does (the edge rule would move outlines by less than that margin).
    let limit = threshold_for(pooled(&first)).powi(2) as f32;
    let mut mask = Mask::new(width, height);
    for (m, &d) in mask.as_bytes_mut().iter_mut().zip(&distances) {
        *m = u8::from(d > limit);
    }
    morphology::open3(&mut mask);

    // Second pass: the surface re-measured without the objects found (and a margin of the edge
    // radius), then the noise without them. The grid morphology shaves the top off a curved
    // surface (a back-lit plate brightest in its middle: curvature times r^2) and fills a cell
    // half covered by an object with its surroundings' extreme; the cell means of the surface's own
    // pixels have neither bias.
    let excluded = morphology::dilate(&mask, edge_radius);
    model.refit(&planes, &excluded);
    let second = residual_scales(
        &planes,
        &model.values,
        model.grid_w,
        &columns,
        &rows,
        Some(&excluded),
    );
    recentre(&mut model, &second);
    let distances = box_distances_sq(&planes, &model, &columns, &rows);
    let noise = pooled(&second);
    let threshold = threshold_for(noise).max(texture_threshold(&distances, w, threshold_for(noise)));
    let mut mask = classify(&distances, width, height, threshold, edge_radius);
    morphology::open3(&mut mask);
    mask = morphology::close(&mask, CLOSE_RADIUS_PX);
    warnings.extend(coverage_warning(&mask, "the surface model"));
    SurfaceOutcome {
        mask,
        noise,
        threshold,
        warnings,
    }
}

/// Of the three grid morphologies, the one the picture fits best: the smallest pooled robust
/// spread of pixel - model ([`residual_scales`]), which it leaves in `model`; ties keep the
/// earlier. Each fails on its own scenes: closing first bridges bright parts spaced closer than
/// the window (coins on cloth), opening first dark ones and removes a bright strip of plate
/// between a dark part and a dark frame, and the alternating filter removes that strip too. Where
/// one fails, a large share of the pixels differ from it, and the MAD grows (on the coins 27 grey
/// for the closing first, against 1 for the others).
fn choose_morphology(
    model: &mut SurfaceModel,
    planes: &[GrayImage; 3],
    columns: &[(usize, usize, f32)],
    rows: &[(usize, usize, f32)],
    radius_cells: usize,
) {
    let mut best = pooled(&residual_scales(
        planes,
        &model.values,
        model.grid_w,
        columns,
        rows,
        None,
    ));
    let alternatives: [GridFilter; 2] = [morphology::open_then_close, morphology::alternating_close_open];
    for f in alternatives {
        let values: [Vec<f32>; 3] =
            std::array::from_fn(|c| f(&model.means[c], model.grid_w, model.grid_h, radius_cells));
        let previous = std::mem::replace(&mut model.values, values);
        let spread = pooled(&residual_scales(
            planes,
            &model.values,
            model.grid_w,
            columns,
            rows,
            None,
        ));
        if spread < best {
            best = spread;
        } else {
            model.values = previous;
        }
    }
}

/// Per channel, the median and MAD-sigma of pixel - bilinear interpolation of `grids` (one value per
/// cell, `gw` cells a row), over every second pixel of every second row (76 800 samples at
/// 640 x 480: the sampling error of the MAD is ~0.3 %), leaving out the pixels of `exclude`.
fn residual_scales(
    planes: &[GrayImage; 3],
    grids: &[Vec<f32>; 3],
    gw: usize,
    columns: &[(usize, usize, f32)],
    rows: &[(usize, usize, f32)],
    exclude: Option<&Mask>,
) -> [RobustScale; 3] {
    let w = columns.len();
    let mut histograms: [ResidualHistogram; 3] = Default::default();
    for (y, &(j0, j1, fy)) in rows.iter().enumerate().step_by(2) {
        for c in 0..3 {
            let grid = &grids[c];
            let plane = &planes[c].as_raw()[y * w..(y + 1) * w];
            for (x, &(i0, i1, fx)) in columns.iter().enumerate().step_by(2) {
                if exclude.is_some_and(|m| m.as_bytes()[y * w + x] != 0) {
                    continue;
                }
                let top = grid[j0 * gw + i0] + fx * (grid[j0 * gw + i1] - grid[j0 * gw + i0]);
                let bottom = grid[j1 * gw + i0] + fx * (grid[j1 * gw + i1] - grid[j1 * gw + i0]);
                let value = top + fy * (bottom - top);
                histograms[c].add(plane[x] as f32 - value);
            }
        }
    }
    histograms.map(|h| {
        h.scale().unwrap_or(RobustScale {
            median: 0.0,
            sigma: 0.0,
        })
    })
}

/// Shift every channel of the model by its residual median.
fn recentre(model: &mut SurfaceModel, scales: &[RobustScale; 3]) {
    for (values, s) in model.values.iter_mut().zip(scales) {
        let shift = s.median as f32;
        values.iter_mut().for_each(|v| *v += shift);
    }
}

/// Squared RGB distance of every pixel to the box of its four surrounding cells (module doc, 3).
fn box_distances_sq(
    planes: &[GrayImage; 3],
    model: &SurfaceModel,
    columns: &[(usize, usize, f32)],
    rows: &[(usize, usize, f32)],
) -> Vec<f32> {
    let (w, gw) = (columns.len(), model.grid_w);
    // Box per pair of cell indices (i0, j0): [lo_r, lo_g, lo_b, hi_r, hi_g, hi_b]; i1 and j1 are
    // functions of i0 and j0, so one box per lower-left cell covers every pixel.
    let boxes: Vec<[f32; 6]> = (0..model.grid_h)
        .flat_map(|j0| (0..gw).map(move |i0| (i0, j0)))
        .map(|(i0, j0)| {
            let (i1, j1) = ((i0 + 1).min(gw - 1), (j0 + 1).min(model.grid_h - 1));
            let mut b = [0.0f32; 6];
            for c in 0..3 {
                let g = &model.values[c];
                let corners = [g[j0 * gw + i0], g[j0 * gw + i1], g[j1 * gw + i0], g[j1 * gw + i1]];
                b[c] = corners.iter().copied().fold(f32::INFINITY, f32::min);
                b[c + 3] = corners.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            }
            b
        })
        .collect();
    let mut out = vec![0.0f32; w * rows.len()];
    for (y, &(j0, _, _)) in rows.iter().enumerate() {
        let row_boxes = &boxes[j0 * gw..(j0 + 1) * gw];
        let p = [
            &planes[0].as_raw()[y * w..(y + 1) * w],
            &planes[1].as_raw()[y * w..(y + 1) * w],
            &planes[2].as_raw()[y * w..(y + 1) * w],
        ];
        for (x, (o, &(i0, _, _))) in out[y * w..(y + 1) * w].iter_mut().zip(columns).enumerate() {
            let b = &row_boxes[i0];
            let mut sum = 0.0f32;
            for c in 0..3 {
                let v = p[c][x] as f32;
                let d = (b[c] - v).max(v - b[c + 3]).max(0.0);
                sum += d * d;
            }
            *o = sum;
        }
    }
    out
}

/// The radius within which an edge's two plateaus are looked for: twice the spread of a step after
/// the low-pass of `blur_sigma_px` and ~1 px of lens blur.
pub(crate) fn edge_radius_px(blur_sigma_px: f64) -> usize {
    (2.0 * (blur_sigma_px.max(0.0).powi(2) + 1.0).sqrt()).ceil() as usize
}

/// 1 where the squared distance exceeds `threshold`^2, and near the surface also reaches a quarter of
/// the largest squared distance within `radius_px` (half the distance: the module doc's edge rule).
pub(crate) fn classify(
    distances_sq: &[f32],
    width: u32,
    height: u32,
    threshold: f64,
    radius_px: usize,
) -> Mask {
    let (w, h) = (width as usize, height as usize);
    let limit = (threshold * threshold) as f32;
    let mut mask = Mask::new(width, height);
    let local_max = morphology::max_filter(distances_sq, w, h, radius_px);
    let local_min = morphology::min_filter(distances_sq, w, h, radius_px);
    for (((m, &d), &high), &low) in mask
        .as_bytes_mut()
        .iter_mut()
        .zip(distances_sq)
        .zip(&local_max)
        .zip(&local_min)
    {
        *m = u8::from(d > limit && (low > limit || d >= 0.25 * high));
    }
    mask
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::scene::test_scenes::{self, Scene};

    fn settings() -> SurfaceSettings {
        SurfaceSettings::default()
    }

    #[test]
    fn uneven_light_vignetting_and_grain_both_polarities_and_a_colour_of_the_tables_luminance() {
        let scene = test_scenes::desk(640, 480, 11);
        let outcome = surface_mask(&scene.rgb, &settings());
        // Every part at IoU 0.9 or more: the grey ring 0.92, the coin and the 12 px yellow pencil
        // 0.96, the others 0.99+. False blobs stay under 40 px.
        let floor = 0.9;
        for object in &scene.objects {
            let iou = test_scenes::local_iou(&outcome.mask, &object.truth, 6);
            assert!(iou >= floor, "{}: IoU {iou:.3} below {floor}", object.name);
        }
        let truths: Vec<&Mask> = scene.objects.iter().map(|o| &o.truth).collect();
        let largest = test_scenes::false_blobs(&outcome.mask, &truths, 3)
            .into_iter()
            .max()
            .unwrap_or(0);
        assert!(largest <= 40, "a false blob of {largest} px");
        assert!(outcome.warnings.is_empty(), "{:?}", outcome.warnings);
        assert!(outcome.threshold >= MIN_DIFFERENCE_GREY);
    }

    #[test]
    fn back_lit_plate_in_a_dark_frame_leaves_no_seam_at_its_edges() {
        let scene = test_scenes::back_lit_plate(640, 480, 5);
        let outcome = surface_mask(&scene.rgb, &settings());
        // The plate is [80, 560) x [60, 420): no object pixel within 8 px of its edges.
        let near_edge = |x: u32, y: u32| {
            let inside_outer = (72..568).contains(&x) && (52..428).contains(&y);
            let inside_inner = (88..552).contains(&x) && (68..412).contains(&y);
            inside_outer && !inside_inner
        };
        let seam = (0..480u32)
            .flat_map(|y| (0..640u32).map(move |x| (x, y)))
            .filter(|&(x, y)| near_edge(x, y) && outcome.mask.get(i64::from(x), i64::from(y)))
            .count();
        assert_eq!(seam, 0, "object pixels along the plate's edges");
        // Every part found, IoU 0.99 each: the plate falls off 12 % from its middle, more than the
        // grid morphology follows, and the adopted cell means and their growth follow it.
        let floor = 0.95;
        for object in &scene.objects {
            let iou = test_scenes::local_iou(&outcome.mask, &object.truth, 6);
            assert!(iou >= floor, "{}: IoU {iou:.3} below {floor}", object.name);
        }
    }

    #[test]
    fn a_uniform_or_empty_picture_has_no_object() {
        let flat = RgbImage::from_pixel(50, 40, image::Rgb([120, 130, 140]));
        let outcome = surface_mask(&flat, &settings());
        assert_eq!(outcome.mask.count(), 0);
        assert_eq!(outcome.threshold, MIN_DIFFERENCE_GREY);
        let empty = surface_mask(&RgbImage::new(0, 7), &settings());
        assert_eq!((empty.mask.width(), empty.mask.height()), (0, 7));
        let one = surface_mask(&RgbImage::new(1, 1), &settings());
        assert_eq!(one.mask.count(), 0);
    }

    #[test]
    fn an_object_wider_than_the_surface_scale_is_surface_and_the_scale_parameter_says_so() {
        let scene: Scene = test_scenes::desk(320, 240, 3);
        // Default scale: 120 px; the desk's objects are narrower. At 12 px the wide ones become
        // surface, so fewer object pixels are found.
        let small = SurfaceSettings {
            surface_scale_px: Some(12.0),
            ..settings()
        };
        let default_count = surface_mask(&scene.rgb, &settings()).mask.count();
        let small_count = surface_mask(&scene.rgb, &small).mask.count();
        assert!(
            small_count * 2 < default_count,
            "{small_count} vs {default_count}"
        );
    }
}
