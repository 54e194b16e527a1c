//! Dense disparity of a rectified pair: census costs, semi-global aggregation, winner-take-all with
//! the uniqueness and left-right checks, sub-pixel parabola, small-speckle removal, then (by
//! default) a background fill of the invalidated pixels along each row; on the whole frame or on a
//! rectangle of the left image.
//!
//! Disparity d of left pixel (x, y) means its match is right pixel (x - d, y). Speckles are the
//! 4-connected regions whose neighbours differ by at most `speckle_range_px`; those smaller than
//! `speckle_window_px` pixels are invalidated (they are mostly mismatches on weak texture).

use super::census::{MAX_CENSUS_BLOCK, census_bits, census_transform};
use super::fill::fill_invalid_rows;
use super::sgm::{INVALID, Paths, SgmSettings, sgm_disparity};
use crate::error::InputError;
use crate::params::Roi;
use image::{GrayImage, ImageBuffer, ImageFormat, Luma};
use serde::Serialize;
use std::io::Cursor;

/// Matcher parameters. Construct with [`DisparityParams::default`]; [`DisparityParams::validate`]
/// checks them (the matcher calls it).
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct DisparityParams {
    /// Smallest disparity searched, px. Default 0.
    pub min_disparity: u32,
    /// How many disparities are searched (min_disparity .. min_disparity + num_disparities). Default 64.
    pub num_disparities: u32,
    /// Census window side, px: 3, 5 or 7. Default 7.
    pub block_size: u32,
    /// SGM penalty for a disparity change of one pixel between neighbours. Default 10.
    pub p1: u16,
    /// SGM penalty for a larger jump. Default 60.
    pub p2: u16,
    /// Aggregation paths. Default five (one sweep, like OpenCV's `MODE_SGBM`).
    pub paths: Paths,
    /// The best cost must be this many percent below every other cost (its neighbours excepted).
    /// Default 0 (off: on the Middlebury pairs the left-right check removes the same mismatches).
    pub uniqueness_pct: u32,
    /// Largest left-right disagreement kept, px; `None` skips the check. Default 2.
    pub lr_max_diff: Option<u32>,
    /// Regions of similar disparity smaller than this are invalidated, px; 0 disables. Default 60.
    pub speckle_window_px: u32,
    /// Neighbours within this disparity difference belong to one region, px. Default 1.5.
    pub speckle_range_px: f32,
    /// Give every pixel left invalid the farther (smaller) of the two disparities bounding it in
    /// its row. Default true: on the Middlebury pairs the guess is right far more often than not,
    /// and a dense map is what the planner's plane fit wants.
    pub fill_invalid: bool,
}

impl Default for DisparityParams {
    fn default() -> Self {
        Self {
            min_disparity: 0,
            num_disparities: 64,
            block_size: 7,
            p1: 10,
            p2: 60,
            paths: Paths::Five,
            uniqueness_pct: 0,
            lr_max_diff: Some(2),
            speckle_window_px: 60,
            speckle_range_px: 1.5,
            fill_invalid: true,
        }
    }
}

/// Upper bounds that keep the u16 path sums from saturating: 8 (C_max + P2) < 2^16 - 1.
const MAX_P2: u16 = 4000;
const MAX_DISPARITIES: u32 = 2048;

impl DisparityParams {
    pub fn validate(&self) -> Result<(), InputError> {
        let range = |name: &str, value: u64, lo: u64, hi: u64| {
            if (lo..=hi).contains(&value) {
                Ok(())
            } else {
                Err(InputError::invalid(
                    name,
                    value,
                    format!("an integer in [{lo}, {hi}]"),
                ))
            }
        };
        range(
            "min_disparity",
            self.min_disparity.into(),
            0,
            MAX_DISPARITIES.into(),
        )?;
        range(
            "num_disparities",
            self.num_disparities.into(),
            1,
            MAX_DISPARITIES.into(),
        )?;
        if self.block_size.is_multiple_of(2) || !(3..=MAX_CENSUS_BLOCK).contains(&self.block_size) {
            return Err(InputError::invalid(
                "block_size",
                self.block_size,
                "one of 3, 5, 7",
            ));
        }
        range("p1", self.p1.into(), 1, MAX_P2.into())?;
        range("p2", self.p2.into(), self.p1.into(), MAX_P2.into())?;
        range("uniqueness_pct", self.uniqueness_pct.into(), 0, 99)?;
        if let Some(d) = self.lr_max_diff {
            range("lr_max_diff", d.into(), 0, MAX_DISPARITIES.into())?;
        }
        range("speckle_window_px", self.speckle_window_px.into(), 0, 1_000_000)?;
        if !(self.speckle_range_px.is_finite() && self.speckle_range_px >= 0.0) {
            return Err(InputError::invalid(
                "speckle_range_px",
                self.speckle_range_px,
                "a finite number >= 0",
            ));
        }
        Ok(())
    }

    fn sgm(&self) -> SgmSettings {
        SgmSettings {
            min_disparity: self.min_disparity as usize,
            num_disparities: self.num_disparities as usize,
            p1: self.p1,
            p2: self.p2,
            paths: self.paths,
            uniqueness_pct: self.uniqueness_pct,
            lr_max_diff: self.lr_max_diff,
            // A match outside the right image costs as much as the worst match.
            out_of_view_cost: census_bits(self.block_size) as u8,
        }
    }
}

/// A disparity per left pixel, row-major; [`DisparityMap::INVALID`] where there is none.
#[derive(Clone, Debug, PartialEq)]
pub struct DisparityMap {
    pub width: u32,
    pub height: u32,
    pub disparity: Vec<f32>,
}

impl DisparityMap {
    /// The marker of "no disparity" (every valid disparity is >= 0).
    pub const INVALID: f32 = INVALID;

    /// A map with no valid pixel.
    pub fn invalid(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            disparity: vec![INVALID; width as usize * height as usize],
        }
    }

    /// The disparity at (x, y), `None` outside the image or where invalid.
    pub fn get(&self, x: u32, y: u32) -> Option<f32> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let d = self.disparity[y as usize * self.width as usize + x as usize];
        (d >= 0.0).then_some(d)
    }

    /// How many pixels have a disparity.
    pub fn valid_count(&self) -> usize {
        self.disparity.iter().filter(|&&d| d >= 0.0).count()
    }

    /// 16-bit grey PNG, value = round(d * 256), 0 = invalid (the Middlebury / KITTI convention).
    pub fn to_png16(&self) -> Vec<u8> {
        let raw: Vec<u16> = self
            .disparity
            .iter()
            .map(|&d| {
                if d >= 0.0 {
                    (d * 256.0).round().clamp(1.0, 65535.0) as u16
                } else {
                    0
                }
            })
            .collect();
        let img: ImageBuffer<Luma<u16>, Vec<u16>> =
            ImageBuffer::from_raw(self.width, self.height, raw).unwrap_or_else(|| ImageBuffer::new(0, 0));
        encode_png(|c| img.write_to(c, ImageFormat::Png))
    }
}

fn encode_png(write: impl FnOnce(&mut Cursor<&mut Vec<u8>>) -> image::ImageResult<()>) -> Vec<u8> {
    let mut out = Vec::new();
    // Encoding a well-formed buffer into memory cannot fail; an empty result would show it.
    if write(&mut Cursor::new(&mut out)).is_err() {
        out.clear();
    }
    out
}

/// Refuse a pair whose images differ in size.
pub fn check_same_size(left: &GrayImage, right: &GrayImage) -> Result<(), InputError> {
    if left.dimensions() != right.dimensions() {
        return Err(InputError::StereoSizeMismatch {
            left_width: left.width(),
            left_height: left.height(),
            right_width: right.width(),
            right_height: right.height(),
        });
    }
    Ok(())
}

/// The disparity of every left pixel.
pub fn disparity_map(
    left: &GrayImage,
    right: &GrayImage,
    params: &DisparityParams,
) -> Result<DisparityMap, InputError> {
    check_same_size(left, right)?;
    params.validate()?;
    let cl = census_transform(left, params.block_size);
    let cr = census_transform(right, params.block_size);
    let mut disparity = sgm_disparity(&cl, &cr, &params.sgm());
    remove_speckles(&mut disparity, left.width() as usize, params);
    if params.fill_invalid {
        fill_invalid_rows(&mut disparity, left.width() as usize);
    }
    Ok(DisparityMap {
        width: left.width(),
        height: left.height(),
        disparity,
    })
}

/// The depth of every valid disparity of `map`, m along the optical axis (0 where there is none,
/// or where the disparity puts the point at or beyond infinity).
pub fn depth_frame(map: &DisparityMap, calibration: &super::Calibration) -> crate::decode::DepthFrame {
    let z_m = map
        .disparity
        .iter()
        .map(|&d| {
            if d < 0.0 {
                return 0.0;
            }
            calibration
                .depth_m(f64::from(d))
                .filter(|z| z.is_finite() && *z < f64::from(f32::MAX))
                .map_or(0.0, |z| z as f32)
        })
        .collect();
    crate::decode::DepthFrame {
        width: map.width,
        height: map.height,
        z_m,
    }
}

/// The disparity of the left pixels inside `roi` (clipped to the image), in a full-size map that is
/// invalid elsewhere. The matcher runs on the rows of `roi` and on its columns extended to the left
/// by the largest disparity, so every pixel of `roi` sees its whole search range; the caller adds a
/// margin around the object so that the census windows and the aggregation paths have context.
pub fn disparity_map_roi(
    left: &GrayImage,
    right: &GrayImage,
    params: &DisparityParams,
    roi: Roi,
) -> Result<DisparityMap, InputError> {
    check_same_size(left, right)?;
    params.validate()?;
    let (w, h) = left.dimensions();
    let (x0, y0, x1, y1) = (roi.x0.min(w), roi.y0.min(h), roi.x1.min(w), roi.y1.min(h));
    let mut map = DisparityMap::invalid(w, h);
    if x0 >= x1 || y0 >= y1 {
        return Ok(map);
    }
    let reach = params.min_disparity + params.num_disparities - 1;
    let xa = x0.saturating_sub(reach);
    let crop = |img: &GrayImage| image::imageops::crop_imm(img, xa, y0, x1 - xa, y1 - y0).to_image();
    let sub = disparity_map(&crop(left), &crop(right), params)?;
    let sub_w = (x1 - xa) as usize;
    for y in y0..y1 {
        let row = &sub.disparity[(y - y0) as usize * sub_w..][..sub_w];
        let out = &mut map.disparity[y as usize * w as usize..][..w as usize];
        out[x0 as usize..x1 as usize].copy_from_slice(&row[(x0 - xa) as usize..]);
    }
    Ok(map)
}

/// Invalidate 4-connected regions of similar disparity smaller than `speckle_window_px`.
fn remove_speckles(disparity: &mut [f32], width: usize, params: &DisparityParams) {
    let window = params.speckle_window_px as usize;
    if window == 0 || width == 0 {
        return;
    }
    let height = disparity.len() / width;
    let range = params.speckle_range_px;
    // 0 = unvisited; regions get labels from 1.
    let mut label = vec![0u32; disparity.len()];
    let mut stack: Vec<usize> = Vec::new();
    let mut members: Vec<usize> = Vec::new();
    let mut next = 0u32;
    for start in 0..disparity.len() {
        if label[start] != 0 || disparity[start] < 0.0 {
            continue;
        }
        next += 1;
        label[start] = next;
        stack.push(start);
        members.clear();
        while let Some(p) = stack.pop() {
            members.push(p);
            let (x, y) = (p % width, p / width);
            let d = disparity[p];
            let mut visit = |q: usize| {
                if label[q] == 0 && disparity[q] >= 0.0 && (disparity[q] - d).abs() <= range {
                    label[q] = next;
                    stack.push(q);
                }
            };
            if x > 0 {
                visit(p - 1);
            }
            if x + 1 < width {
                visit(p + 1);
            }
            if y > 0 {
                visit(p - width);
            }
            if y + 1 < height {
                visit(p + width);
            }
        }
        if members.len() < window {
            for &p in &members {
                disparity[p] = INVALID;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A random-texture pair in which the right image is the left shifted by `shift` px.
    fn shifted_pair(w: u32, h: u32, shift: u32, seed: u64) -> (GrayImage, GrayImage) {
        let mut state = seed | 1;
        let mut noise = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 56) as u8
        };
        let wide = GrayImage::from_fn(w + shift, h, |_, _| Luma([noise()]));
        // right(x) = left(x + shift), so left pixel x matches right pixel x - shift.
        let left = image::imageops::crop_imm(&wide, 0, 0, w, h).to_image();
        let right = image::imageops::crop_imm(&wide, shift, 0, w, h).to_image();
        (left, right)
    }

    #[test]
    fn a_uniform_shift_is_recovered_to_the_nearest_pixel_everywhere() {
        let (left, right) = shifted_pair(80, 40, 7, 3);
        let params = DisparityParams {
            num_disparities: 16,
            ..DisparityParams::default()
        };
        let map = disparity_map(&left, &right, &params).unwrap();
        // The parabola through three aggregated costs is biased by up to ~0.3 px on an exact integer
        // shift (pixel locking: the SGM cost curve is not a parabola), hence half a pixel.
        let mut checked = 0;
        for y in 3..37 {
            for x in 20..77 {
                let d = map.get(x, y).expect("textured pixel has a disparity");
                assert!((d - 7.0).abs() < 0.5, "({x}, {y}): {d} (tolerance 0.5 px)");
                checked += 1;
            }
        }
        assert!(checked > 1000);
    }

    #[test]
    fn the_roi_path_agrees_with_the_full_frame_inside_the_roi() {
        let (left, right) = shifted_pair(120, 60, 5, 11);
        let params = DisparityParams {
            num_disparities: 16,
            ..DisparityParams::default()
        };
        let roi = Roi {
            x0: 40,
            y0: 10,
            x1: 100,
            y1: 50,
        };
        let map = disparity_map_roi(&left, &right, &params, roi).unwrap();
        assert_eq!(map.get(10, 10), None);
        for y in 14..46 {
            for x in 44..96 {
                let d = map.get(x, y).expect("inside the roi");
                assert!((d - 5.0).abs() < 0.5, "({x}, {y}): {d} (tolerance 0.5 px)");
            }
        }
    }

    #[test]
    fn pairs_of_different_sizes_are_refused() {
        let err = disparity_map(
            &GrayImage::new(10, 10),
            &GrayImage::new(11, 10),
            &DisparityParams::default(),
        )
        .unwrap_err();
        assert_eq!(err.code(), "stereo_size_mismatch");
    }

    #[test]
    fn out_of_range_parameters_are_refused_by_name() {
        for p in [
            DisparityParams {
                block_size: 4,
                ..Default::default()
            },
            DisparityParams {
                block_size: 9,
                ..Default::default()
            },
            DisparityParams {
                num_disparities: 0,
                ..Default::default()
            },
            DisparityParams {
                p1: 10,
                p2: 5,
                ..Default::default()
            },
            DisparityParams {
                p2: 5000,
                ..Default::default()
            },
            DisparityParams {
                uniqueness_pct: 100,
                ..Default::default()
            },
            DisparityParams {
                speckle_range_px: f32::NAN,
                ..Default::default()
            },
        ] {
            let err = p.validate().unwrap_err();
            assert_eq!(err.code(), "invalid_parameter", "{p:?}");
        }
    }

    #[test]
    fn png16_stores_a_256th_of_a_pixel_and_zero_for_invalid() {
        let map = DisparityMap {
            width: 2,
            height: 1,
            disparity: vec![INVALID, 12.5],
        };
        let img = image::load_from_memory(&map.to_png16()).unwrap().to_luma16();
        assert_eq!(img.as_raw(), &vec![0u16, 3200]);
    }

    #[test]
    fn speckles_smaller_than_the_window_are_invalidated_and_larger_regions_kept() {
        let mut d = vec![10.0f32; 10 * 10];
        d[55] = 30.0;
        let params = DisparityParams {
            speckle_window_px: 5,
            speckle_range_px: 1.0,
            ..Default::default()
        };
        remove_speckles(&mut d, 10, &params);
        assert_eq!(d[55], INVALID);
        assert_eq!(d.iter().filter(|&&v| v == 10.0).count(), 99);
    }

    proptest! {
        #[test]
        fn every_disparity_is_invalid_or_inside_the_search_range(
            seed in 1u64..1000, shift in 0u32..12, min in 0u32..4,
        ) {
            let (left, right) = shifted_pair(40, 16, shift, seed);
            let params = DisparityParams { min_disparity: min, num_disparities: 12, ..Default::default() };
            let map = disparity_map(&left, &right, &params).unwrap();
            for &d in &map.disparity {
                prop_assert!(d == INVALID || (d >= min as f32 - 0.5 && d <= (min + 11) as f32 + 0.5), "{}", d);
            }
        }
    }
}
