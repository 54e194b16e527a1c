//! Object mask (paper, visual information phase): grey image to the binary region of the object.
//!
//! Gaussian low-pass ([`blur`]), then either Otsu's threshold ([`otsu`], default) or Canny edges
//! and the region they enclose ([`canny`], the paper's route), or a mask supplied by the client;
//! polarity picks the object's side; an optional region of interest clears everything outside it.
//! The object is the largest 8-connected component, with its holes filled so that pin-holes make no
//! contour ([`component`]).
//!
//! Decisions, in one place:
//! - ROI: clipped to the image (warning `roi_clipped`); one entirely outside is an input error.
//!   Everything (blur, threshold, border tests) runs on the ROI as if it were the whole image, and
//!   the pixels outside it are background.
//! - Polarity `auto`: the background is the class (at or below the threshold, or above it) holding
//!   the majority of the ROI's border pixels; on a tie the object is the dark class.
//! - Contrast: a split whose two classes' mean grey levels are less than [`MIN_CONTRAST_GREY`]
//!   apart is not an object on a background (warning `low_contrast`). The Canny route applies the
//!   same minimum to edges, as a floor on the strong-edge threshold.
//! - No object (uniform image, low contrast, no edges, nothing enclosed, largest component below
//!   `min_area_px`) is an outcome, not an error: `object: None` and a `no_object_found` warning
//!   saying why.
//! - An object reaching the ROI's or image's edge gets `object_touches_border`: its contour
//!   follows that edge there, not the object.

pub mod bitmap;
pub mod blur;
pub mod canny;
pub mod component;
pub mod otsu;

pub use bitmap::Mask;

use crate::error::{InputError, Warning};
use crate::params::{PlanParams, Polarity, Roi, Segmentation};
use image::GrayImage;
use std::borrow::Cow;

/// Smallest difference between the object's and the background's mean grey level, grey levels.
/// Below it the two classes are read as one surface with shading or noise, not as an object.
pub const MIN_CONTRAST_GREY: f64 = 8.0;

/// What the mask stage found.
#[derive(Clone, Debug, PartialEq)]
pub struct MaskOutcome {
    /// The object: the largest 8-connected component, holes filled; None when there is no object.
    pub object: Option<Mask>,
    /// The grey threshold used (Otsu level), when one was used.
    pub threshold: Option<u8>,
    pub warnings: Vec<Warning>,
}

/// The binary segmentation of a grey image, before components: the segmentation's own window.
#[derive(Clone, Debug, PartialEq)]
pub struct BinaryOutcome {
    /// Object pixels of the window (the roi, or the whole image), or why there are none.
    pub binary: Result<Mask, String>,
    /// The window segmented: the roi clipped to the image, or the whole image.
    pub window: Window,
    /// The grey threshold used (Otsu level), when one was used.
    pub threshold: Option<u8>,
    pub warnings: Vec<Warning>,
}

/// Segment `gray` by `params.segmentation` (Otsu or Canny; the colour routes live in `scene`, and
/// `auto` and `surface` read as Otsu here)
/// inside the roi, after the Gaussian low-pass.
pub fn binary_mask(gray: &GrayImage, params: &PlanParams) -> Result<BinaryOutcome, InputError> {
    let (width, height) = gray.dimensions();
    let mut warnings = Vec::new();
    let window = Window::resolve(params.roi, width, height, &mut warnings)?;
    let mut threshold = None;
    let binary = if window.width == 0 || window.height == 0 {
        Err(format!("the image has no pixels ({width}x{height})"))
    } else {
        let blurred = blur::gaussian_blur(&window.crop(gray), params.blur_sigma);
        let segmented = match params.segmentation {
            // The colour route needs the colour picture (`scene`); on grey alone, Otsu.
            Segmentation::Auto | Segmentation::Surface | Segmentation::Otsu => {
                threshold_route(&blurred, params.polarity, &mut warnings)
            }
            Segmentation::Canny => canny_route(&blurred, params, &mut warnings),
        };
        threshold = segmented.0;
        segmented.1
    };
    Ok(BinaryOutcome {
        binary,
        window,
        threshold,
        warnings,
    })
}

/// The largest object's mask in `gray` (or in `client_mask`, non-zero = object, when given), at
/// the image's size: [`binary_mask`], then its largest component with holes filled.
///
/// ```
/// use graspd::{mask::object_mask, params::PlanParams};
/// let gray = image::GrayImage::from_fn(40, 30, |x, y| {
///     image::Luma([if (10..30).contains(&x) && (5..25).contains(&y) { 30 } else { 220 }])
/// });
/// let mut params = PlanParams::default();
/// params.blur_sigma = 0.0; // blurring would round the corners by a pixel each
/// let outcome = object_mask(&gray, None, &params).unwrap();
/// assert_eq!(outcome.object.unwrap().count(), 400);
/// ```
pub fn object_mask(
    gray: &GrayImage,
    client_mask: Option<&GrayImage>,
    params: &PlanParams,
) -> Result<MaskOutcome, InputError> {
    let (width, height) = gray.dimensions();
    if let Some(m) = client_mask
        && m.dimensions() != (width, height)
    {
        return Err(InputError::MaskSizeMismatch {
            mask_width: m.width(),
            mask_height: m.height(),
            image_width: width,
            image_height: height,
        });
    }
    let BinaryOutcome {
        binary,
        window,
        threshold,
        mut warnings,
    } = match client_mask {
        Some(m) => {
            let mut warnings = Vec::new();
            let window = Window::resolve(params.roi, width, height, &mut warnings)?;
            let mut binary = Mask::new(window.width, window.height);
            for (b, &v) in binary.as_bytes_mut().iter_mut().zip(window.crop(m).as_raw()) {
                *b = u8::from(v != 0);
            }
            BinaryOutcome {
                binary: Ok(binary),
                window,
                threshold: None,
                warnings,
            }
        }
        None => binary_mask(gray, params)?,
    };
    let place = window.describe(width, height);
    let object = binary.and_then(|binary| {
        let component = component::largest_component_filled(binary).ok_or_else(|| {
            let source = if client_mask.is_some() {
                "the client mask"
            } else {
                "the segmentation"
            };
            format!("{source} has no object pixel in {place}")
        })?;
        let min_area_px = params.min_area_in(window.width, window.height, false);
        if (component.filled_area_px as f64) < min_area_px {
            return Err(format!(
                "the largest component has {} px (holes filled), below min_area_px = {min_area_px}",
                component.filled_area_px
            ));
        }
        if component::touches_border(&component.mask) {
            warnings.push(Warning::new(
                "object_touches_border",
                format!(
                    "the object reaches the edge of {place}; the contour there follows that edge, \
                     not the object's outline"
                ),
            ));
        }
        Ok(window.paste(component.mask, width, height))
    });
    let object = match object {
        Ok(object) => Some(object),
        Err(reason) => {
            warnings.push(Warning::new("no_object_found", reason));
            None
        }
    };
    Ok(MaskOutcome {
        object,
        threshold,
        warnings,
    })
}

/// Otsu route: the threshold, and the pixels on the object's side of it (or why there are none).
fn threshold_route(
    blurred: &GrayImage,
    polarity: Polarity,
    warnings: &mut Vec<Warning>,
) -> (Option<u8>, Result<Mask, String>) {
    let histogram = otsu::grey_histogram(blurred);
    let Some(split) = otsu::otsu_split(&histogram) else {
        return (None, Err(uniform_reason(&histogram)));
    };
    let level = u8::try_from(split.level).unwrap_or(u8::MAX);
    if split.contrast() < MIN_CONTRAST_GREY {
        let message = low_contrast_message(level, split.low_mean, split.high_mean);
        warnings.push(Warning::new("low_contrast", message.clone()));
        return (Some(level), Err(message));
    }
    let dark = object_is_dark(polarity, blurred, level);
    let mut binary = Mask::new(blurred.width(), blurred.height());
    for (b, &v) in binary.as_bytes_mut().iter_mut().zip(blurred.as_raw()) {
        *b = u8::from((v <= level) == dark);
    }
    (Some(level), Ok(binary))
}

/// Canny route: edges, then the region they enclose. The Otsu level (with the polarity) is used
/// only to tell whether a region cut by the border is object, and is reported when it was.
fn canny_route(
    blurred: &GrayImage,
    params: &PlanParams,
    warnings: &mut Vec<Warning>,
) -> (Option<u8>, Result<Mask, String>) {
    let half = blur::gaussian_half_kernel(params.blur_sigma);
    let floor = canny::step_edge_magnitude(&half, MIN_CONTRAST_GREY);
    let edges = canny::canny_edges(blurred, floor);
    let histogram = otsu::grey_histogram(blurred);
    let split = otsu::otsu_split(&histogram);
    if edges.edge_px == 0 {
        let reason = match split {
            None => uniform_reason(&histogram),
            Some(s) if s.contrast() < MIN_CONTRAST_GREY => {
                let level = u8::try_from(s.level).unwrap_or(u8::MAX);
                let message = low_contrast_message(level, s.low_mean, s.high_mean);
                warnings.push(Warning::new("low_contrast", message.clone()));
                message
            }
            Some(_) => format!(
                "no edge reaches the strong-edge threshold of {} (Sobel magnitude; the floor is \
                 {floor:.1}, the response to a {MIN_CONTRAST_GREY}-grey-level step)",
                edges.high_threshold
            ),
        };
        return (None, Err(reason));
    }
    let rule = split.filter(|s| s.contrast() >= MIN_CONTRAST_GREY).map(|s| {
        let level = u8::try_from(s.level).unwrap_or(u8::MAX);
        (level, object_is_dark(params.polarity, blurred, level))
    });
    let region = canny::enclosed_region(&edges, blurred, |mean| match rule {
        // Class "<= level" holds integer greys below level + 0.5.
        Some((level, true)) => mean <= level as f64 + 0.5,
        Some((level, false)) => mean > level as f64 + 0.5,
        None => false,
    });
    if region.count() == 0 {
        return (
            rule.map(|r| r.0),
            Err(format!(
                "the {} edge pixels (thresholds {} / {}) enclose no region, and no region cut by \
                 the border is on the object's side",
                edges.edge_px, edges.low_threshold, edges.high_threshold
            )),
        );
    }
    (rule.map(|r| r.0), Ok(region))
}

fn uniform_reason(histogram: &[u64; 256]) -> String {
    match histogram.iter().position(|&c| c > 0) {
        Some(g) => format!("the image is uniform: every pixel has grey level {g}"),
        None => "the image has no pixels".to_string(),
    }
}

fn low_contrast_message(level: u8, dark_mean: f64, light_mean: f64) -> String {
    format!(
        "at Otsu level {level} the two grey classes have means {dark_mean:.1} and {light_mean:.1}, \
         {:.1} grey levels apart, below the minimum contrast of {MIN_CONTRAST_GREY}",
        light_mean - dark_mean
    )
}

/// Whether the object is the dark class (`<= level`) of `gray`, by `polarity`.
fn object_is_dark(polarity: Polarity, gray: &GrayImage, level: u8) -> bool {
    match polarity {
        Polarity::DarkObject => true,
        Polarity::LightObject => false,
        Polarity::Auto => {
            let (w, h) = (gray.width() as usize, gray.height() as usize);
            let raw = gray.as_raw();
            let (mut dark, mut light) = (0u64, 0u64);
            component::for_each_border_pixel(w, h, |x, y| {
                if raw[y * w + x] <= level {
                    dark += 1;
                } else {
                    light += 1;
                }
            });
            // The majority of the border is background; a tie makes the object the dark class.
            light >= dark
        }
    }
}

/// The part of the image that is segmented: the ROI clipped to the image, or the whole image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Window {
    pub x0: u32,
    pub y0: u32,
    pub width: u32,
    pub height: u32,
    pub is_roi: bool,
}

impl Window {
    /// The roi clipped to a `width` x `height` image (warning `roi_clipped`), or the whole image;
    /// an roi entirely outside is an input error.
    pub fn resolve(
        roi: Option<Roi>,
        width: u32,
        height: u32,
        warnings: &mut Vec<Warning>,
    ) -> Result<Self, InputError> {
        let Some(r) = roi else {
            return Ok(Self {
                x0: 0,
                y0: 0,
                width,
                height,
                is_roi: false,
            });
        };
        if r.x0 >= width || r.y0 >= height || r.x0 >= r.x1 || r.y0 >= r.y1 {
            return Err(InputError::invalid(
                "roi",
                format!("{},{},{},{}", r.x0, r.y0, r.x1, r.y1),
                format!(
                    "a region overlapping the {width}x{height} image (x0 < {width}, y0 < {height}, \
                     x0 < x1, y0 < y1)"
                ),
            ));
        }
        let (x1, y1) = (r.x1.min(width), r.y1.min(height));
        if (x1, y1) != (r.x1, r.y1) {
            warnings.push(Warning::new(
                "roi_clipped",
                format!(
                    "the roi {},{},{},{} extends past the {width}x{height} image; used {},{},{},{}",
                    r.x0, r.y0, r.x1, r.y1, r.x0, r.y0, x1, y1
                ),
            ));
        }
        Ok(Self {
            x0: r.x0,
            y0: r.y0,
            width: x1 - r.x0,
            height: y1 - r.y0,
            is_roi: true,
        })
    }

    fn is_whole(&self, width: u32, height: u32) -> bool {
        (self.x0, self.y0, self.width, self.height) == (0, 0, width, height)
    }

    /// "the roi x0,y0,x1,y1" or "the WxH image", for messages.
    pub fn describe(&self, width: u32, height: u32) -> String {
        if self.is_roi {
            format!(
                "the roi {},{},{},{}",
                self.x0,
                self.y0,
                self.x0 + self.width,
                self.y0 + self.height
            )
        } else {
            format!("the {width}x{height} image")
        }
    }

    /// The window's pixels of `image` (borrowed when the window is the whole image).
    pub fn crop<'a, P: image::Pixel + 'static>(
        &self,
        image: &'a image::ImageBuffer<P, Vec<P::Subpixel>>,
    ) -> Cow<'a, image::ImageBuffer<P, Vec<P::Subpixel>>> {
        if self.is_whole(image.width(), image.height()) {
            return Cow::Borrowed(image);
        }
        let channels = usize::from(P::CHANNEL_COUNT);
        let (iw, w) = (image.width() as usize * channels, self.width as usize * channels);
        let raw = image.as_raw();
        let mut out = Vec::with_capacity(w * self.height as usize);
        for y in self.y0 as usize..(self.y0 + self.height) as usize {
            let start = y * iw + self.x0 as usize * channels;
            out.extend_from_slice(&raw[start..start + w]);
        }
        Cow::Owned(image::ImageBuffer::from_raw(self.width, self.height, out).unwrap_or_default())
    }

    /// `mask` (the window's size) placed in an otherwise empty mask of the image's size.
    fn paste(&self, mask: Mask, width: u32, height: u32) -> Mask {
        if self.is_whole(width, height) {
            return mask;
        }
        let mut full = Mask::new(width, height);
        let (iw, w) = (width as usize, self.width as usize);
        let dst = full.as_bytes_mut();
        for (row, src) in mask.as_bytes().chunks_exact(w).enumerate() {
            let start = (self.y0 as usize + row) * iw + self.x0 as usize;
            dst[start..start + w].copy_from_slice(src);
        }
        full
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ParamValue;
    use proptest::prelude::*;
    use std::collections::VecDeque;

    fn params(pairs: &[(&str, &str)]) -> PlanParams {
        let mut p = PlanParams::default();
        for &(name, value) in pairs {
            p.set(name, ParamValue::Text(value)).unwrap();
        }
        p
    }

    fn codes(outcome: &MaskOutcome) -> Vec<&'static str> {
        outcome.warnings.iter().map(|w| w.code).collect()
    }

    /// `w` x `h` image of grey `ground` with the pixels where `inside` holds set to `object`.
    fn picture(w: u32, h: u32, ground: u8, object: u8, inside: impl Fn(u32, u32) -> bool) -> GrayImage {
        GrayImage::from_fn(w, h, |x, y| {
            image::Luma([if inside(x, y) { object } else { ground }])
        })
    }

    fn in_rect(x0: u32, y0: u32, x1: u32, y1: u32) -> impl Fn(u32, u32) -> bool {
        move |x, y| (x0..x1).contains(&x) && (y0..y1).contains(&y)
    }

    fn in_disc(cx: f64, cy: f64, r: f64) -> impl Fn(u32, u32) -> bool {
        move |x, y| (x as f64 + 0.5 - cx).powi(2) + (y as f64 + 0.5 - cy).powi(2) <= r * r
    }

    /// Deterministic noise in [-amplitude, amplitude] (a small linear congruential generator).
    fn add_noise(gray: &mut GrayImage, amplitude: i32) {
        let mut state = 12345u32;
        for p in gray.pixels_mut() {
            state = state.wrapping_mul(1_103_515_245).wrapping_add(12345);
            let n = ((state >> 16) % (2 * amplitude as u32 + 1)) as i32 - amplitude;
            p.0[0] = (p.0[0] as i32 + n).clamp(0, 255) as u8;
        }
    }

    fn relative_error(got: u64, truth: u64) -> f64 {
        (got as f64 - truth as f64).abs() / truth as f64
    }

    #[test]
    fn auto_polarity_finds_a_dark_object_on_light_ground_and_a_light_one_on_dark_ground() {
        let rect = in_rect(20, 15, 70, 45);
        for (ground, object) in [(220u8, 30u8), (25, 200)] {
            let gray = picture(90, 60, ground, object, &rect);
            let exact = object_mask(&gray, None, &params(&[("blur_sigma", "0")])).unwrap();
            let mask = exact.object.unwrap();
            assert_eq!(mask, Mask::from_fn(90, 60, &rect), "ground {ground}");
            assert!(exact.warnings.is_empty(), "{:?}", exact.warnings);
            let t = exact.threshold.unwrap();
            assert!(t >= ground.min(object) && t < ground.max(object));
            let blurred = object_mask(&gray, None, &PlanParams::default()).unwrap();
            let area = blurred.object.unwrap().count();
            assert!(
                relative_error(area, 1500) < 0.01,
                "ground {ground}: area {area} vs 1500 (1 %)"
            );
        }
    }

    #[test]
    fn auto_polarity_on_an_evenly_split_border_takes_the_dark_side_as_object() {
        // Left half dark, right half light: the border is half each.
        let gray = picture(40, 20, 200, 40, |x, _| x < 20);
        let outcome = object_mask(&gray, None, &params(&[("blur_sigma", "0")])).unwrap();
        assert_eq!(outcome.object.unwrap(), Mask::from_fn(40, 20, |x, _| x < 20));
    }

    #[test]
    fn forced_polarity_takes_the_named_side_even_when_it_is_the_background() {
        let gray = picture(40, 30, 220, 30, in_rect(10, 10, 30, 20));
        let dark = object_mask(
            &gray,
            None,
            &params(&[("polarity", "dark_object"), ("blur_sigma", "0")]),
        );
        assert_eq!(dark.unwrap().object.map(|m| m.count()), Some(200));
        // The light ground is one component around the rectangle; the rectangle is its hole.
        let light = params(&[("polarity", "light_object"), ("blur_sigma", "0")]);
        let light = object_mask(&gray, None, &light).unwrap();
        assert_eq!(light.object.as_ref().map(Mask::count), Some(40 * 30));
        assert!(codes(&light).contains(&"object_touches_border"));
    }

    #[test]
    fn the_largest_component_wins_over_a_smaller_one() {
        let small = in_rect(5, 5, 15, 15);
        let large = in_rect(30, 8, 60, 40);
        let gray = picture(70, 50, 200, 40, |x, y| small(x, y) || large(x, y));
        let outcome = object_mask(&gray, None, &PlanParams::default()).unwrap();
        let mask = outcome.object.unwrap();
        assert!(mask.get(45, 20) && !mask.get(10, 10));
        assert!(
            relative_error(mask.count(), 30 * 32) < 0.01,
            "area {} (1 %)",
            mask.count()
        );
    }

    #[test]
    fn diagonal_pixels_connect_under_eight_connectivity() {
        // Two 10 x 10 blocks meeting at one corner are one object of 200 px.
        let a = in_rect(5, 5, 15, 15);
        let b = in_rect(15, 15, 25, 25);
        let client = picture(30, 30, 0, 255, |x, y| a(x, y) || b(x, y));
        let gray = GrayImage::new(30, 30);
        let outcome = object_mask(&gray, Some(&client), &PlanParams::default()).unwrap();
        assert_eq!(outcome.object.unwrap().count(), 200);
        assert_eq!(outcome.threshold, None, "a client mask is not thresholded");
    }

    #[test]
    fn a_pin_hole_is_filled() {
        let rect = in_rect(10, 10, 30, 25);
        let gray = picture(40, 35, 230, 20, |x, y| rect(x, y) && (x, y) != (17, 16));
        let outcome = object_mask(&gray, None, &params(&[("blur_sigma", "0")])).unwrap();
        let mask = outcome.object.unwrap();
        assert!(mask.get(17, 16));
        assert_eq!(mask.count(), 20 * 15);
    }

    #[test]
    fn an_roi_clears_everything_outside_it() {
        let large = in_rect(40, 5, 75, 45);
        let small = in_rect(8, 10, 22, 30);
        let gray = picture(80, 50, 210, 35, |x, y| large(x, y) || small(x, y));
        let outcome = object_mask(&gray, None, &params(&[("roi", "2,2,30,40")])).unwrap();
        assert!(outcome.warnings.is_empty(), "{:?}", outcome.warnings);
        let mask = outcome.object.unwrap();
        assert_eq!(
            (mask.width(), mask.height()),
            (80, 50),
            "the mask has the image's size"
        );
        assert!(mask.get(15, 20) && !mask.get(50, 20));
        assert!(
            relative_error(mask.count(), 14 * 20) < 0.02,
            "area {} (2 %)",
            mask.count()
        );
    }

    #[test]
    fn an_roi_past_the_image_is_clipped_with_a_warning_and_one_outside_is_an_error() {
        let gray = picture(60, 40, 200, 30, in_rect(20, 10, 40, 30));
        let clipped = object_mask(&gray, None, &params(&[("roi", "10,5,500,35")])).unwrap();
        assert!(codes(&clipped).contains(&"roi_clipped"), "{:?}", clipped.warnings);
        let area = clipped.object.unwrap().count();
        assert!(
            relative_error(area, 400) < 0.02,
            "area {area} vs 400 (2 %: the blur rounds corners)"
        );
        let err = object_mask(&gray, None, &params(&[("roi", "60,0,70,10")])).unwrap_err();
        assert!(
            matches!(&err, InputError::InvalidParameter { name, .. } if name == "roi"),
            "{err:?}"
        );
        assert!(err.to_string().contains("60x40"), "{err}");
    }

    #[test]
    fn an_object_cut_by_the_roi_edge_is_reported_as_touching_the_border() {
        let gray = picture(60, 40, 200, 30, in_rect(20, 10, 40, 30));
        let outcome = object_mask(&gray, None, &params(&[("roi", "0,0,30,40")])).unwrap();
        assert!(codes(&outcome).contains(&"object_touches_border"));
        assert!(outcome.warnings[0].message.contains("roi"));
        assert!(relative_error(outcome.object.unwrap().count(), 200) < 0.02);
    }

    #[test]
    fn a_client_mask_of_another_size_is_refused_and_one_of_the_right_size_honours_the_roi() {
        let gray = GrayImage::new(20, 10);
        let err = object_mask(&gray, Some(&GrayImage::new(10, 20)), &PlanParams::default()).unwrap_err();
        assert_eq!(
            err,
            InputError::MaskSizeMismatch {
                mask_width: 10,
                mask_height: 20,
                image_width: 20,
                image_height: 10
            }
        );
        let client = picture(20, 10, 0, 1, in_rect(2, 2, 18, 9));
        let p = params(&[("roi", "0,0,10,10"), ("min_area_px", "1")]);
        let mask = object_mask(&gray, Some(&client), &p).unwrap().object.unwrap();
        assert_eq!(mask, Mask::from_fn(20, 10, in_rect(2, 2, 10, 9)));
    }

    #[test]
    fn canny_finds_a_filled_rectangle_and_a_disc_within_two_percent() {
        let p = params(&[("segmentation", "canny")]);
        let rect = in_rect(30, 25, 130, 105);
        let gray = picture(160, 130, 215, 45, &rect);
        let outcome = object_mask(&gray, None, &p).unwrap();
        let area = outcome.object.unwrap().count();
        assert!(
            relative_error(area, 8000) < 0.02,
            "rectangle area {area} vs 8000 (2 %)"
        );
        assert!(outcome.warnings.is_empty(), "{:?}", outcome.warnings);

        let disc = in_disc(80.0, 70.0, 40.0);
        let truth = Mask::from_fn(160, 140, &disc).count();
        let mut gray = picture(160, 140, 40, 190, &disc);
        add_noise(&mut gray, 12);
        let area = object_mask(&gray, None, &p).unwrap().object.unwrap().count();
        assert!(
            relative_error(area, truth) < 0.02,
            "disc area {area} vs {truth} (2 %)"
        );
    }

    #[test]
    fn canny_finds_a_rectangle_cut_by_the_image_border() {
        let p = params(&[("segmentation", "canny")]);
        let rect = in_rect(0, 20, 60, 70);
        let gray = picture(150, 100, 200, 50, &rect);
        let outcome = object_mask(&gray, None, &p).unwrap();
        assert!(
            codes(&outcome).contains(&"object_touches_border"),
            "{:?}",
            outcome.warnings
        );
        let area = outcome.object.unwrap().count();
        assert!(relative_error(area, 3000) < 0.02, "area {area} vs 3000 (2 %)");
        assert!(
            outcome.threshold.is_some(),
            "the Otsu level decided the border region"
        );
    }

    #[test]
    fn canny_and_otsu_agree_on_a_noisy_scene() {
        let disc = in_disc(60.0, 50.0, 25.0);
        let rect = in_rect(100, 20, 150, 80);
        let mut gray = picture(170, 100, 180, 70, |x, y| disc(x, y) || rect(x, y));
        add_noise(&mut gray, 20);
        let otsu = object_mask(&gray, None, &PlanParams::default())
            .unwrap()
            .object
            .unwrap();
        let canny = object_mask(&gray, None, &params(&[("segmentation", "canny")]))
            .unwrap()
            .object
            .unwrap();
        assert!(otsu.get(125, 50) && canny.get(125, 50), "both pick the rectangle");
        let differing = otsu
            .as_bytes()
            .iter()
            .zip(canny.as_bytes())
            .filter(|(a, b)| a != b)
            .count();
        assert!(
            differing < 60,
            "{differing} pixels differ (of 3000; tolerance 2 %)"
        );
    }

    #[test]
    fn constant_tiny_black_and_white_images_have_no_object() {
        for gray in [
            GrayImage::new(0, 0),
            GrayImage::new(1, 1),
            GrayImage::new(30, 20),
            GrayImage::from_pixel(30, 20, image::Luma([255])),
            GrayImage::from_pixel(7, 3, image::Luma([91])),
            GrayImage::from_pixel(1, 50, image::Luma([3])),
        ] {
            for segmentation in ["otsu", "canny"] {
                let p = params(&[("segmentation", segmentation)]);
                let outcome = object_mask(&gray, None, &p).unwrap();
                assert!(outcome.object.is_none(), "{:?} {segmentation}", gray.dimensions());
                let found = outcome.warnings.iter().find(|w| w.code == "no_object_found");
                assert!(found.is_some(), "{:?}", outcome.warnings);
            }
        }
        let gray = GrayImage::new(5, 5);
        let outcome = object_mask(&gray, Some(&GrayImage::new(5, 5)), &PlanParams::default()).unwrap();
        assert!(outcome.object.is_none());
        assert!(outcome.warnings[0].message.contains("client mask"));
    }

    #[test]
    fn two_shades_closer_than_the_minimum_contrast_are_no_object() {
        let gray = picture(50, 40, 120, 125, in_rect(10, 10, 40, 30));
        for segmentation in ["otsu", "canny"] {
            let outcome = object_mask(&gray, None, &params(&[("segmentation", segmentation)])).unwrap();
            assert!(outcome.object.is_none(), "{segmentation}");
            assert_eq!(
                codes(&outcome),
                ["low_contrast", "no_object_found"],
                "{segmentation}"
            );
        }
    }

    #[test]
    fn a_largest_component_below_the_minimum_area_is_no_object() {
        let gray = picture(40, 40, 200, 20, in_rect(10, 10, 17, 17));
        let outcome = object_mask(&gray, None, &params(&[("blur_sigma", "0")])).unwrap();
        assert!(outcome.object.is_none());
        assert!(
            outcome.warnings[0].message.contains("49 px"),
            "{:?}",
            outcome.warnings
        );
        let p = params(&[("blur_sigma", "0"), ("min_area_px", "49")]);
        assert_eq!(object_mask(&gray, None, &p).unwrap().object.unwrap().count(), 49);
    }

    fn eight_neighbours(x: usize, y: usize, w: usize, h: usize) -> impl Iterator<Item = (usize, usize)> {
        (-1i64..=1)
            .flat_map(|dy| (-1i64..=1).map(move |dx| (dx, dy)))
            .filter(|&d| d != (0, 0))
            .map(move |(dx, dy)| (x as i64 + dx, y as i64 + dy))
            .filter(move |&(nx, ny)| nx >= 0 && ny >= 0 && nx < w as i64 && ny < h as i64)
            .map(|(nx, ny)| (nx as usize, ny as usize))
    }

    /// The pixels of `set` connected to `start` (breadth first; 4- or 8-connected).
    fn bfs(set: &[bool], w: usize, h: usize, start: usize, four: bool) -> Vec<bool> {
        let mut seen = vec![false; w * h];
        seen[start] = true;
        let mut queue = VecDeque::from([start]);
        while let Some(i) = queue.pop_front() {
            for (nx, ny) in eight_neighbours(i % w, i / w, w, h) {
                let j = ny * w + nx;
                if four && nx != i % w && ny != i / w {
                    continue;
                }
                if set[j] && !seen[j] {
                    seen[j] = true;
                    queue.push_back(j);
                }
            }
        }
        seen
    }

    fn arbitrary_image() -> impl Strategy<Value = GrayImage> {
        (1u32..20, 1u32..20).prop_flat_map(|(w, h)| {
            proptest::collection::vec(
                proptest::sample::select(vec![20u8, 60, 140, 230]),
                (w * h) as usize,
            )
            .prop_map(move |v| GrayImage::from_raw(w, h, v).unwrap_or_default())
        })
    }

    proptest! {
        #[test]
        fn any_image_with_any_settings_gives_an_image_sized_object_inside_the_roi_or_a_reason(
            gray in arbitrary_image(),
            canny in proptest::bool::ANY,
            polarity in proptest::sample::select(vec!["auto", "dark_object", "light_object"]),
            sigma in proptest::sample::select(vec!["0", "0.5", "1.4", "3", "50"]),
            roi in (0u32..24, 0u32..24, 1u32..30, 1u32..30),
        ) {
            let (x0, y0, dx, dy) = roi;
            let roi = format!("{x0},{y0},{},{}", x0 + dx, y0 + dy);
            let segmentation = if canny { "canny" } else { "otsu" };
            let p = params(&[
                ("segmentation", segmentation),
                ("polarity", polarity),
                ("blur_sigma", sigma),
                ("roi", &roi),
                ("min_area_px", "1"),
            ]);
            let (w, h) = gray.dimensions();
            match object_mask(&gray, None, &p) {
                Err(e) => prop_assert!(x0 >= w || y0 >= h, "unexpected error {}", e),
                Ok(outcome) => {
                    let no_object = codes(&outcome).contains(&"no_object_found");
                    prop_assert_eq!(outcome.object.is_none(), no_object);
                    if let Some(object) = outcome.object {
                        prop_assert_eq!((object.width(), object.height()), (w, h));
                        prop_assert!(object.count() > 0);
                        for y in 0..h {
                            for x in 0..w {
                                let inside = x >= x0 && x < x0 + dx && y >= y0 && y < y0 + dy;
                                prop_assert!(inside || !object.get(x as i64, y as i64));
                            }
                        }
                    }
                }
            }
        }

        #[test]
        fn the_object_is_one_hole_free_eight_connected_component_of_the_thresholded_set(
            gray in arbitrary_image(),
        ) {
            let p = params(&[("blur_sigma", "0"), ("polarity", "dark_object"), ("min_area_px", "1")]);
            let outcome = object_mask(&gray, None, &p).unwrap();
            let (w, h) = (gray.width() as usize, gray.height() as usize);
            let Some(object) = outcome.object else {
                let levels = otsu::grey_histogram(&gray).iter().filter(|&&c| c > 0).count();
                prop_assert!(levels <= 1 || codes(&outcome).contains(&"low_contrast"));
                return Ok(());
            };
            let t = outcome.threshold.unwrap();
            let thresholded: Vec<bool> = gray.as_raw().iter().map(|&v| v <= t).collect();
            let inside: Vec<bool> = object.as_bytes().iter().map(|&v| v == 1).collect();
            let first = inside.iter().position(|&v| v).unwrap();
            // One 8-connected component.
            prop_assert_eq!(bfs(&inside, w, h, first, false), inside.clone());
            // Hole-free: the 4-connected outside reaches every non-object pixel.
            let outside: Vec<bool> = inside.iter().map(|&v| !v).collect();
            let mut reached = vec![false; w * h];
            component::for_each_border_pixel(w, h, |x, y| {
                let i = y * w + x;
                if outside[i] && !reached[i] {
                    for (r, s) in reached.iter_mut().zip(bfs(&outside, w, h, i, true)) {
                        *r |= s;
                    }
                }
            });
            prop_assert_eq!(&reached, &outside);
            // Its outline lies on thresholded pixels, and no thresholded pixel touches it from outside.
            for i in 0..w * h {
                let (x, y) = (i % w, i / w);
                let on_ring = x == 0 || y == 0 || x == w - 1 || y == h - 1;
                // Outline: 4-adjacent to the outside (a filled hole may meet it at a corner).
                let edge = inside[i]
                    && (on_ring
                        || eight_neighbours(x, y, w, h)
                            .any(|(nx, ny)| (nx == x || ny == y) && !inside[ny * w + nx]));
                prop_assert!(!edge || thresholded[i], "outline pixel ({}, {}) is not thresholded", x, y);
                let touching = !inside[i] && eight_neighbours(x, y, w, h).any(|(nx, ny)| inside[ny * w + nx]);
                prop_assert!(!(touching && thresholded[i]), "({}, {}) was cut off", x, y);
            }
            // Largest: no other thresholded component is bigger than the object's own pixels.
            let own = (0..w * h).filter(|&i| inside[i] && thresholded[i]).count();
            let rest: Vec<bool> = (0..w * h).map(|i| thresholded[i] && !inside[i]).collect();
            for i in 0..w * h {
                if rest[i] {
                    let size = bfs(&rest, w, h, i, false).iter().filter(|&&v| v).count();
                    prop_assert!(size <= own, "a component of {} beats the object's {}", size, own);
                }
            }
        }
    }
}
