//! Outlines found by depth moved onto the picture's visible border: depth edges are blurred by
//! the sensor (a structured-light shadow, a stereo matcher's window that straddles the edge), the
//! colour edge is sharp.
//!
//! For each object, in a band of [`BAND_PX`] pixels either side of its depth outline (chamfer
//! distance, steps 1 and sqrt 2), every pixel's colour is classed as object or surround by two
//! Gaussians with per-channel variances (a texture's spread is in them): the
//! object's, fitted to its pixels [`BAND_PX`] to 2 [`BAND_PX`] inside the outline, and the
//! surround's, fitted to the pixels as far outside that belong to no object. A pixel is the
//! object's when its log-likelihood under the object's Gaussian is the larger. The object is then
//! its core (deeper than the band) with the band pixels classed as object, less other objects'
//! pixels, its largest 8-connected component with holes filled.
//!
//! Only where colour tells the two apart: with a separation
//! s = sqrt(sum_c (mu_o,c - mu_s,c)^2 / ((var_o,c + var_s,c) / 2)) under [`MIN_SEPARATION`] (a white
//! box on a white table, a part the colour of its tray), the depth outline stays.

use crate::mask::Mask;
use crate::mask::component::{Blob, components_filled};
use image::RgbImage;

/// Half-width of the band in which pixels are classed again, px.
pub const BAND_PX: f32 = 8.0;

/// Smallest colour separation of object and surround at which the outline follows the colour.
pub const MIN_SEPARATION: f64 = 3.0;

/// Fewest pixels of either model.
const MIN_MODEL_PIXELS: usize = 30;

/// Variance floor of a channel, grey levels squared (the 8-bit quantum and a little noise).
const MIN_VARIANCE: f64 = 4.0;

/// Chamfer distance from each pixel to the nearest pixel where `inside` is `target` (0 there).
fn distance_to(inside: &[bool], w: usize, h: usize, target: bool) -> Vec<f32> {
    const DIAGONAL: f32 = std::f32::consts::SQRT_2;
    let mut d: Vec<f32> = inside
        .iter()
        .map(|&v| if v == target { 0.0 } else { f32::INFINITY })
        .collect();
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let mut best = d[i];
            if x > 0 {
                best = best.min(d[i - 1] + 1.0);
            }
            if y > 0 {
                best = best.min(d[i - w] + 1.0);
                if x > 0 {
                    best = best.min(d[i - w - 1] + DIAGONAL);
                }
                if x + 1 < w {
                    best = best.min(d[i - w + 1] + DIAGONAL);
                }
            }
            d[i] = best;
        }
    }
    for y in (0..h).rev() {
        for x in (0..w).rev() {
            let i = y * w + x;
            let mut best = d[i];
            if x + 1 < w {
                best = best.min(d[i + 1] + 1.0);
            }
            if y + 1 < h {
                best = best.min(d[i + w] + 1.0);
                if x + 1 < w {
                    best = best.min(d[i + w + 1] + DIAGONAL);
                }
                if x > 0 {
                    best = best.min(d[i + w - 1] + DIAGONAL);
                }
            }
            d[i] = best;
        }
    }
    d
}

/// A colour class: per-channel mean and variance.
#[derive(Clone, Copy, Debug)]
struct Gaussian {
    mean: [f64; 3],
    variance: [f64; 3],
}

impl Gaussian {
    fn fit(samples: &[[f64; 3]]) -> Option<Self> {
        if samples.len() < MIN_MODEL_PIXELS {
            return None;
        }
        let n = samples.len() as f64;
        let mut mean = [0.0; 3];
        for s in samples {
            for c in 0..3 {
                mean[c] += s[c] / n;
            }
        }
        let mut variance = [0.0; 3];
        for s in samples {
            for c in 0..3 {
                variance[c] += (s[c] - mean[c]).powi(2) / n;
            }
        }
        Some(Self {
            mean,
            variance: variance.map(|v| v.max(MIN_VARIANCE)),
        })
    }

    fn log_likelihood(&self, x: [f64; 3]) -> f64 {
        (0..3)
            .map(|c| -0.5 * ((x[c] - self.mean[c]).powi(2) / self.variance[c] + self.variance[c].ln()))
            .sum()
    }

    fn separation(&self, other: &Self) -> f64 {
        (0..3)
            .map(|c| (self.mean[c] - other.mean[c]).powi(2) / (0.5 * (self.variance[c] + other.variance[c])))
            .sum::<f64>()
            .sqrt()
    }
}

/// Every blob of `binary` (the window's object pixels) refined against `rgb` (the window's
/// picture), and the object pixels afterwards: each blob's component, not the holes its mask
/// fills (what [`Blob::component_area_px`] counts). Blobs below `min_area_px` afterwards are
/// dropped.
pub fn refine_to_colour(
    blobs: Vec<Blob>,
    binary: &Mask,
    rgb: &RgbImage,
    min_area_px: f64,
) -> (Vec<Blob>, Mask) {
    let mut object = Mask::new(binary.width(), binary.height());
    let blobs = blobs
        .into_iter()
        .filter_map(
            |blob| match refine_blob(&blob, binary, rgb, min_area_px, &mut object) {
                Ok(refined) => refined,
                Err(()) => {
                    mark_own(&blob, |x, y| binary.get(i64::from(x), i64::from(y)), &mut object);
                    Some(blob)
                }
            },
        )
        .collect();
    (blobs, object)
}

/// Sets in `object` the pixels of `blob`'s mask that `own(x, y)` (window coordinates) says are
/// its component's.
fn mark_own(blob: &Blob, own: impl Fn(u32, u32) -> bool, object: &mut Mask) {
    for y in 0..blob.mask.height() {
        for x in 0..blob.mask.width() {
            let (wx, wy) = (blob.origin.0 + x, blob.origin.1 + y);
            if blob.mask.get(i64::from(x), i64::from(y)) && own(wx, wy) {
                object.set(wx, wy, true);
            }
        }
    }
}

/// `Err(())` when colour cannot tell (the blob stays as it is); `Ok(None)` when the refined object
/// is too small. The refined blob's component pixels are set in `object_pixels`.
#[allow(clippy::result_unit_err)]
fn refine_blob(
    blob: &Blob,
    binary: &Mask,
    rgb: &RgbImage,
    min_area_px: f64,
    object_pixels: &mut Mask,
) -> Result<Option<Blob>, ()> {
    let (ww, wh) = rgb.dimensions();
    let reach = (2.0 * BAND_PX).ceil() as u32 + 1;
    let (bw, bh) = (blob.mask.width(), blob.mask.height());
    let x0 = blob.origin.0.saturating_sub(reach);
    let y0 = blob.origin.1.saturating_sub(reach);
    let x1 = (blob.origin.0 + bw + reach).min(ww);
    let y1 = (blob.origin.1 + bh + reach).min(wh);
    let (w, h) = ((x1 - x0) as usize, (y1 - y0) as usize);
    let at = |i: usize| (x0 + (i % w) as u32, y0 + (i / w) as u32);
    let inside: Vec<bool> = (0..w * h)
        .map(|i| {
            let (x, y) = at(i);
            blob.contains(x, y)
        })
        .collect();
    // Pixels of other objects: never claimed, never the surround's model.
    let other: Vec<bool> = (0..w * h)
        .map(|i| {
            let (x, y) = at(i);
            !inside[i] && binary.get(i64::from(x), i64::from(y))
        })
        .collect();
    let depth_in = distance_to(&inside, w, h, false);
    let depth_out = distance_to(&inside, w, h, true);
    let colour: Vec<[f64; 3]> = (0..w * h)
        .map(|i| {
            let (x, y) = at(i);
            rgb.get_pixel(x, y).0.map(f64::from)
        })
        .collect();
    let ring = |d: f32| d > BAND_PX && d <= 2.0 * BAND_PX;
    let object_samples: Vec<[f64; 3]> = (0..w * h)
        .filter(|&i| inside[i] && ring(depth_in[i]))
        .map(|i| colour[i])
        .collect();
    let surround_samples: Vec<[f64; 3]> = (0..w * h)
        .filter(|&i| !inside[i] && !other[i] && ring(depth_out[i]))
        .map(|i| colour[i])
        .collect();
    let (Some(object), Some(surround)) = (Gaussian::fit(&object_samples), Gaussian::fit(&surround_samples))
    else {
        return Err(());
    };
    if object.separation(&surround) < MIN_SEPARATION {
        return Err(());
    }
    let refined = Mask::from_fn(w as u32, h as u32, |x, y| {
        let i = y as usize * w + x as usize;
        if other[i] {
            return false;
        }
        let core = inside[i] && depth_in[i] > BAND_PX;
        let band = (inside[i] && depth_in[i] <= BAND_PX) || (!inside[i] && depth_out[i] <= BAND_PX);
        core || (band && object.log_likelihood(colour[i]) > surround.log_likelihood(colour[i]))
    });
    let Some(mut best) = components_filled(&refined, min_area_px)
        .into_iter()
        .max_by_key(|b| b.filled_area_px)
    else {
        return Ok(None);
    };
    best.origin = (best.origin.0 + x0, best.origin.1 + y0);
    let (bx, by) = best.origin;
    // A part the frame cuts stays cut when its outline moves: the border rule reads the depth's
    // component as well as the refined one.
    best.touches_border = blob.touches_border
        || bx == 0
        || by == 0
        || bx + best.mask.width() >= ww
        || by + best.mask.height() >= wh;
    mark_own(
        &best,
        |x, y| refined.get(i64::from(x - x0), i64::from(y - y0)),
        object_pixels,
    );
    Ok(Some(best))
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    /// A 120 x 90 picture: a dark textured square (30..80 x 20..70) on a light textured table.
    fn picture() -> RgbImage {
        RgbImage::from_fn(120, 90, |x, y| {
            let t = ((x * 7 + y * 13) % 11) as u8;
            if (30..80).contains(&x) && (20..70).contains(&y) {
                Rgb([40 + t, 50 + t, 45 + t])
            } else {
                Rgb([190 + t, 180 + t, 170 + t])
            }
        })
    }

    fn blob_of(binary: &Mask) -> Blob {
        components_filled(binary, 10.0).remove(0)
    }

    #[test]
    fn a_depth_outline_short_of_the_colour_edge_moves_onto_it() {
        // The depth found the square 5 px short on its right and 3 px past its top.
        let binary = Mask::from_fn(120, 90, |x, y| (30..75).contains(&x) && (17..70).contains(&y));
        let (refined, object) = refine_to_colour(vec![blob_of(&binary)], &binary, &picture(), 10.0);
        assert_eq!(refined.len(), 1);
        let b = &refined[0];
        assert_eq!(b.origin, (30, 20), "the box starts at the colour edge");
        assert_eq!((b.mask.width(), b.mask.height()), (50, 50));
        assert_eq!(b.filled_area_px, 2500);
        assert_eq!(object.count(), b.component_area_px);
    }

    #[test]
    fn a_pocket_of_the_table_s_colour_in_the_band_is_a_hole_of_the_blob_not_an_object_pixel() {
        // A table-coloured patch just inside the square's left edge, within the band.
        let mut rgb = picture();
        for y in 40..50 {
            for x in 33..38 {
                rgb.put_pixel(x, y, Rgb([195, 185, 175]));
            }
        }
        let binary = Mask::from_fn(120, 90, |x, y| (30..80).contains(&x) && (20..70).contains(&y));
        let (refined, object) = refine_to_colour(vec![blob_of(&binary)], &binary, &rgb, 10.0);
        let b = &refined[0];
        assert_eq!((b.filled_area_px, b.component_area_px), (2500, 2450));
        assert_eq!(object.count(), 2450, "the pocket is no object pixel");
        assert!(!object.get(35, 45) && object.get(31, 45));
    }

    #[test]
    fn without_colour_contrast_the_depth_outline_stays() {
        let flat = RgbImage::from_fn(120, 90, |x, y| {
            let t = ((x * 7 + y * 13) % 11) as u8;
            Rgb([120 + t, 120 + t, 120 + t])
        });
        let binary = Mask::from_fn(120, 90, |x, y| (30..75).contains(&x) && (17..70).contains(&y));
        let (refined, object) = refine_to_colour(vec![blob_of(&binary)], &binary, &flat, 10.0);
        assert_eq!(refined, vec![blob_of(&binary)]);
        assert_eq!(object, binary);
    }

    #[test]
    fn the_chamfer_distance_counts_diagonals_as_root_two() {
        let inside = vec![true, false, false, false, false, false, false, false, false];
        let d = distance_to(&inside, 3, 3, true);
        assert_eq!(d[0], 0.0);
        assert_eq!(d[1], 1.0);
        assert!((d[4] - std::f32::consts::SQRT_2).abs() < 1e-6);
        assert!((d[8] - 2.0 * std::f32::consts::SQRT_2).abs() < 1e-6);
    }
}
