//! Object pixels against a reference picture of the empty scene (a fixed cell's table, tray or tote,
//! photographed once): what differs from the reference beyond the difference's own noise, except
//! shadows (darker, same chromaticity).
//!
//! Per channel c, after the same Gaussian low-pass on both pictures:
//! 1. exposure: a global gain g_c = median of I_c / B_c over the pixels where the reference is not
//!    black (B_c >= [`MIN_REFERENCE_GREY`]), first over all of them, then again without the object
//!    pixels; the median ignores the objects while they are a minority. A gain outside
//!    [1 - [`EXPOSURE_WARNING`], 1 + [`EXPOSURE_WARNING`]] is applied and reported
//!    (`exposure_changed`);
//! 2. difference d = I - g B (the reference's colour, re-exposed), its noise sigma = the MAD-sigma
//!    of d_c pooled over the channels (robust: the objects are the outliers), the threshold
//!    T = max(floor, k sigma) as in [`super::surface`];
//! 3. shadows: with b = g B, the colours the surface can show are r b for r in
//!    [[`SHADOW_MIN_RATIO`], 1] (lit, or darker with the same chromaticity: shadow, but not black).
//!    A pixel's distance is its distance to that segment, |I - r* b| with r* = I.b / b.b clamped
//!    to the segment, and it is object when that exceeds T: a shadow is |e| = |I - r b| <= T, the
//!    same colour darker to within the noise. Measuring to the segment (not to b) also keeps the
//!    edge rule right where an object meets its own shadow: a blend of object and shadow is as far
//!    from the segment as its share of object, so the edge is found at the 50 % point, not pushed
//!    into the shadow. An object as dark and as grey as a shadow on a grey table cannot be told from
//!    one by colour; the minimum ratio keeps black and near-black objects;
//! 4. the same edge rule and 3 x 3 opening as [`super::surface`];
//! 5. a region that differs from the lit surface but is shadow everywhere by colour, with no
//!    object pixel in it, has no caster: it is a dark grey part ([`lone_shadows_are_parts`]).

use super::morphology;
use super::noise::ResidualHistogram;
use super::surface::{
    SurfaceOutcome, SurfaceSettings, blurred_planes, classify, coverage_warning, edge_radius_px, pooled,
    threshold_for,
};
use crate::error::{InputError, Warning};
use crate::mask::Mask;
use image::{GrayImage, RgbImage};

/// Reference channel values below this (grey levels) do not vote for the gain: their ratio is noise.
pub const MIN_REFERENCE_GREY: f64 = 16.0;

/// Gain change beyond which `exposure_changed` is reported.
pub const EXPOSURE_WARNING: f64 = 0.15;

/// Shadows are at least this fraction of the lit surface's brightness; darker is an object.
pub const SHADOW_MIN_RATIO: f64 = 0.3;

/// Smallest region that is all shadow by colour and is taken as a part (px, holes filled): a
/// shadow's caster outside the picture leaves smaller slivers at the border.
pub const MIN_LONE_SHADOW_PX: f64 = 400.0;

/// Gains farther than this from 1 are not believed (the median then sat on an object): 4x either way.
const MAX_GAIN: f64 = 4.0;

/// The object mask of `rgb` against `background`, the same scene empty (module doc).
pub fn reference_mask(
    rgb: &RgbImage,
    background: &RgbImage,
    settings: &SurfaceSettings,
) -> Result<SurfaceOutcome, InputError> {
    if rgb.dimensions() != background.dimensions() {
        return Err(InputError::BackgroundSizeMismatch {
            background_width: background.width(),
            background_height: background.height(),
            image_width: rgb.width(),
            image_height: rgb.height(),
        });
    }
    let (width, height) = rgb.dimensions();
    let mut warnings = Vec::new();
    if width == 0 || height == 0 {
        return Ok(SurfaceOutcome {
            mask: Mask::new(width, height),
            noise: 0.0,
            threshold: threshold_for(0.0),
            warnings,
        });
    }
    let planes = blurred_planes(rgb, settings.blur_sigma_px);
    let reference = blurred_planes(background, settings.blur_sigma_px);

    let mut gains = channel_gains(&planes, &reference, None);
    let (mut noise, (mut distances, _)) = differences(&planes, &reference, gains);
    let mut threshold = threshold_for(noise);
    let edge_radius = edge_radius_px(settings.blur_sigma_px);
    let first = classify(&distances, width, height, threshold, edge_radius);
    // Second pass without the objects: their pixels bias the gain's median and widen the MAD.
    gains = channel_gains(&planes, &reference, Some(&first));
    let to_lit;
    (noise, (distances, to_lit)) = differences(&planes, &reference, gains);
    threshold = threshold_for(noise);
    let mut mask = classify(&distances, width, height, threshold, edge_radius);
    morphology::open3(&mut mask);
    lone_shadows_are_parts(&mut mask, &to_lit, threshold, MIN_LONE_SHADOW_PX);

    if let Some(&g) = gains
        .iter()
        .max_by(|a, b| (*a - 1.0).abs().total_cmp(&(*b - 1.0).abs()))
        && (g - 1.0).abs() > EXPOSURE_WARNING
    {
        warnings.push(Warning::new(
            "exposure_changed",
            format!(
                "the picture's exposure differs from the background's by a gain of {:.2} {:.2} {:.2} \
                 (R G B); compensated, but a re-taken background would be more reliable",
                gains[0], gains[1], gains[2]
            ),
        ));
    }
    warnings.extend(coverage_warning(&mask, "the background picture"));
    Ok(SurfaceOutcome {
        mask,
        noise,
        threshold,
        warnings,
    })
}

/// Per channel, the median of picture / reference over the pixels where the reference is bright
/// enough and `exclude` is not set (module doc, 1). 1 where no pixel votes.
fn channel_gains(planes: &[GrayImage; 3], reference: &[GrayImage; 3], exclude: Option<&Mask>) -> [f64; 3] {
    std::array::from_fn(|c| {
        // The ratio times 32 in the histogram's grey bins: ratios in [0, 8) at 1/256 resolution.
        let mut histogram = ResidualHistogram::default();
        let min = MIN_REFERENCE_GREY as u8;
        for (i, (&v, &b)) in planes[c]
            .as_raw()
            .iter()
            .zip(reference[c].as_raw())
            .enumerate()
            .step_by(2)
        {
            if b < min || exclude.is_some_and(|m| m.as_bytes()[i] != 0) {
                continue;
            }
            histogram.add((v as f32 / b as f32) * 32.0);
        }
        histogram
            .scale()
            .map(|s| s.median / 32.0)
            .filter(|g| (1.0 / MAX_GAIN..=MAX_GAIN).contains(g))
            .unwrap_or(1.0)
    })
}

/// The pooled noise of d = I - g B, and per pixel the squared distance that counts: to the nearest
/// colour the surface takes lit or in shadow, r b with r in [SHADOW_MIN_RATIO, 1] (module doc, 3).
/// The distance needs the threshold, which needs the noise: the noise is measured first. Also per
/// pixel the squared distance to the lit surface b itself (for [`lone_shadows_are_parts`]).
fn differences(
    planes: &[GrayImage; 3],
    reference: &[GrayImage; 3],
    gains: [f64; 3],
) -> (f64, (Vec<f32>, Vec<f32>)) {
    let mut histograms: [ResidualHistogram; 3] = Default::default();
    for c in 0..3 {
        let g = gains[c] as f32;
        for (&v, &b) in planes[c].as_raw().iter().zip(reference[c].as_raw()).step_by(2) {
            histograms[c].add(v as f32 - g * b as f32);
        }
    }
    let scales = histograms.map(|h| {
        h.scale().unwrap_or(super::noise::RobustScale {
            median: 0.0,
            sigma: 0.0,
        })
    });
    let noise = pooled(&scales);
    let threshold = threshold_for(noise) as f32;
    let (limit, min_ratio) = (threshold * threshold, SHADOW_MIN_RATIO as f32);
    let g = gains.map(|g| g as f32);
    let p = [planes[0].as_raw(), planes[1].as_raw(), planes[2].as_raw()];
    let q = [
        reference[0].as_raw(),
        reference[1].as_raw(),
        reference[2].as_raw(),
    ];
    let distances = (0..p[0].len())
        .map(|i| {
            let v = [p[0][i] as f32, p[1][i] as f32, p[2][i] as f32];
            let b = [
                g[0] * q[0][i] as f32,
                g[1] * q[1][i] as f32,
                g[2] * q[2][i] as f32,
            ];
            let bb: f32 = b.iter().map(|x| x * x).sum();
            // A black reference pixel has no colour to keep: its shadow is itself.
            let r = if bb > limit {
                ((v[0] * b[0] + v[1] * b[1] + v[2] * b[2]) / bb).clamp(min_ratio, 1.0)
            } else {
                1.0
            };
            let to_segment = (0..3).map(|c| (v[c] - r * b[c]).powi(2)).sum::<f32>();
            let to_lit = (0..3).map(|c| (v[c] - b[c]).powi(2)).sum::<f32>();
            (to_segment, to_lit)
        })
        .unzip();
    (noise, distances)
}

/// Pixels that differ from the lit surface, in 8-connected regions none of whose pixels is object:
/// a shadow is cast by an object beside it, so a region that is all "shadow" by colour is a part as
/// dark and as grey as a shadow (a dark grey bracket in a grey tote), and becomes object. Regions
/// below `min_part_px` (holes filled) stay shadow.
fn lone_shadows_are_parts(mask: &mut Mask, to_lit_sq: &[f32], threshold: f64, min_part_px: f64) {
    let (width, height) = (mask.width(), mask.height());
    let limit = (threshold * threshold) as f32;
    let mut changed = Mask::new(width, height);
    for (c, &d) in changed.as_bytes_mut().iter_mut().zip(to_lit_sq) {
        *c = u8::from(d > limit);
    }
    morphology::open3(&mut changed);
    let blobs = crate::mask::component::components_filled(&changed, min_part_px);
    for blob in blobs {
        let (ox, oy) = (blob.origin.0 as usize, blob.origin.1 as usize);
        let (bw, w) = (blob.mask.width() as usize, width as usize);
        let rows = blob.mask.as_bytes().chunks_exact(bw.max(1));
        let has_object = rows.clone().enumerate().any(|(y, row)| {
            let start = (oy + y) * w + ox;
            row.iter()
                .zip(&mask.as_bytes()[start..start + bw])
                .any(|(&b, &m)| b != 0 && m != 0)
        });
        if has_object {
            continue;
        }
        let out = mask.as_bytes_mut();
        for (y, row) in rows.enumerate() {
            let start = (oy + y) * w + ox;
            for (o, &b) in out[start..start + bw].iter_mut().zip(row) {
                *o |= b;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::test_scenes;

    #[test]
    fn objects_are_found_and_their_soft_shadows_are_background_despite_a_gain_change() {
        let (background, scene) = test_scenes::reference_pair(640, 480, 21, 1.06);
        let outcome = reference_mask(&scene.rgb, &background, &SurfaceSettings::default()).unwrap();
        test_scenes::assert_objects_found(&scene, &outcome.mask, 0.9, 40);
        let shadow = scene.shadow.as_ref().unwrap();
        let in_shadow = shadow.count();
        let shadow_found = shadow
            .as_bytes()
            .iter()
            .zip(outcome.mask.as_bytes())
            .filter(|&(&s, &m)| s != 0 && m != 0)
            .count();
        assert!(in_shadow > 5000, "the scene has a shadow ({in_shadow} px)");
        assert!(
            (shadow_found as f64) < 0.01 * in_shadow as f64,
            "{shadow_found} of {in_shadow} shadow pixels were called object"
        );
        assert!(outcome.warnings.is_empty(), "{:?}", outcome.warnings);
    }

    #[test]
    fn a_large_exposure_change_is_compensated_and_reported() {
        let (background, scene) = test_scenes::reference_pair(320, 240, 4, 1.3);
        let outcome = reference_mask(&scene.rgb, &background, &SurfaceSettings::default()).unwrap();
        test_scenes::assert_objects_found(&scene, &outcome.mask, 0.85, 40);
        assert!(
            outcome.warnings.iter().any(|w| w.code == "exposure_changed"),
            "{:?}",
            outcome.warnings
        );
    }

    #[test]
    fn a_background_of_another_size_is_a_typed_error() {
        let err = reference_mask(
            &RgbImage::new(40, 30),
            &RgbImage::new(40, 31),
            &SurfaceSettings::default(),
        )
        .unwrap_err();
        assert_eq!(err.code(), "background_size_mismatch");
        assert_eq!(
            err.to_string(),
            "the background picture is 40x31 but the image is 40x30 (the empty scene must come from the same \
             camera at the same size)"
        );
        let empty = reference_mask(
            &RgbImage::new(0, 3),
            &RgbImage::new(0, 3),
            &SurfaceSettings::default(),
        );
        assert_eq!(empty.unwrap().mask.count(), 0);
    }

    #[test]
    fn the_same_picture_twice_has_no_object() {
        let (background, _) = test_scenes::reference_pair(160, 120, 9, 1.0);
        let outcome = reference_mask(&background, &background, &SurfaceSettings::default()).unwrap();
        assert_eq!(outcome.mask.count(), 0);
    }
}
