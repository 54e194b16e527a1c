//! Scene: a picture to the objects in it, each an 8-connected region with its holes filled.
//!
//! The object pixels come from one of: a client's label image (each distinct non-zero value one
//! object), a reference picture of the empty scene ([`reference`]), or the segmentation of the
//! picture itself (`segmentation`: the colour photo against a model of its support surface,
//! [`surface`], or Otsu or Canny on grey, in `mask`). [`objects`] turns them into objects: the
//! components at least `min_area_px` large (holes filled), segmented ones made of touching parts
//! cut into them (by colour on the colour routes, [`colour_split`], then at the necks between
//! round parts, [`split`]; unless `split_touching=off`), border-touching segmented ones
//! dropped unless `border_objects=keep`, numbered by area (largest first), then the selection
//! (`at`, `objects=largest`, `max_objects`). Other front ends (depth, stereo) plug in by producing
//! a binary mask or a label image and calling the same selection.

pub mod colour_split;
pub mod crease;
pub mod depth;
pub mod depth_background;
pub mod dropout;
pub mod jump;
pub mod morphology;
pub mod noise;
pub mod objects;
pub mod reference;
pub mod refine;
pub mod split;
pub mod support;
pub mod surface;
#[cfg(test)]
pub(crate) mod test_scenes;

pub use objects::{Found, FoundObject};

use crate::decode::{DepthFrame, LabelImage, Picture};
use crate::error::{InputError, Warning};
use crate::geometry::camera::Pinhole;
use crate::mask::Mask;
use crate::mask::{BinaryOutcome, Window, binary_mask};
use crate::params::{PlanParams, Segmentation, SplitTouching};
use image::RgbImage;

/// What a plan is asked to look at.
#[derive(Clone, Copy, Debug)]
pub struct SceneInput<'a> {
    pub picture: &'a Picture,
    /// A client's mask or label image of the same size.
    pub labels: Option<&'a LabelImage>,
    /// A picture of the empty scene from the same camera.
    pub background: Option<&'a RgbImage>,
    /// A registered depth frame: objects are what stands on the support surface ([`depth`]).
    pub depth: Option<DepthInput<'a>>,
}

/// A depth frame registered to the picture, its camera and the heights that count.
#[derive(Clone, Copy, Debug)]
pub struct DepthInput<'a> {
    pub frame: &'a DepthFrame,
    pub camera: Pinhole,
    pub settings: depth::DepthSettings,
    /// A depth frame of the empty scene from the same camera: only what stands in front of it is
    /// object ([`depth_background`]).
    pub background: Option<&'a DepthFrame>,
    /// What the frame's pixels without depth are: only a sensor's are joined to the objects they
    /// border ([`dropout`]).
    pub dropouts: dropout::Dropouts,
}

/// The objects of `input`, numbered and selected by `params`.
pub fn find_objects(input: SceneInput<'_>, params: &PlanParams) -> Result<Found, InputError> {
    let (width, height) = input.picture.gray.dimensions();
    if let Some(m) = input.labels
        && (m.width, m.height) != (width, height)
    {
        return Err(InputError::MaskSizeMismatch {
            mask_width: m.width,
            mask_height: m.height,
            image_width: width,
            image_height: height,
        });
    }
    if let Some(b) = input.background
        && b.dimensions() != (width, height)
    {
        return Err(InputError::BackgroundSizeMismatch {
            background_width: b.width(),
            background_height: b.height(),
            image_width: width,
            image_height: height,
        });
    }
    if let Some(at) = params.at
        && (at.x >= width || at.y >= height)
    {
        return Err(InputError::AtOutsideImage {
            x: at.x,
            y: at.y,
            width,
            height,
        });
    }
    if let Some(labels) = input.labels {
        let mut warnings = Vec::new();
        let window = Window::resolve(params.roi, width, height, &mut warnings)?;
        let candidates = objects::label_blobs(labels, &window, params, &mut warnings);
        return Ok(objects::select(
            candidates,
            window,
            objects::Source::Client,
            params,
            warnings,
            width,
            height,
        ));
    }
    let route = match params.segmentation {
        Segmentation::Auto if input.picture.colour => Segmentation::Surface,
        Segmentation::Auto => Segmentation::Otsu,
        chosen => chosen,
    };
    if let Some(d) = input.depth
        && (d.frame.width, d.frame.height) != (width, height)
    {
        return Err(InputError::DepthSizeMismatch {
            depth_width: d.frame.width,
            depth_height: d.frame.height,
            image_width: width,
            image_height: height,
        });
    }
    if let Some(b) = input.depth.and_then(|d| d.background)
        && (b.width, b.height) != (width, height)
    {
        return Err(InputError::BackgroundSizeMismatch {
            background_width: b.width,
            background_height: b.height,
            image_width: width,
            image_height: height,
        });
    }
    let mut support_plane = None;
    let segmented = match (input.depth, input.background, route) {
        (Some(d), _, _) => {
            let (outcome, plane) = depth_route(d, &input.picture.rgb, params)?;
            support_plane = plane;
            outcome
        }
        (None, Some(background), _) => colour_mask(input.picture, Some(background), params)?,
        (None, None, Segmentation::Surface) => colour_mask(input.picture, None, params)?,
        (None, None, _) => {
            let grey = PlanParams {
                segmentation: route,
                ..params.clone()
            };
            binary_mask(&input.picture.gray, &grey)?
        }
    };
    let mut warnings = segmented.warnings;
    let source = if input.depth.is_some() {
        objects::Source::Depth
    } else {
        objects::Source::Segmentation
    };
    let candidates = match segmented.binary {
        Ok(mut binary) => {
            let min_area_px = params.min_area_in(
                segmented.window.width,
                segmented.window.height,
                source == objects::Source::Depth,
            );
            let mut blobs = crate::mask::component::components_filled(&binary, min_area_px);
            let colour =
                input.depth.is_some() || input.background.is_some() || route == Segmentation::Surface;
            let rgb = colour.then(|| segmented.window.crop(&input.picture.rgb));
            if let (Some(rgb), Some(_)) = (&rgb, input.depth) {
                // Depth edges are blurred; the picture's are where the object's border is seen.
                (blobs, binary) = refine::refine_to_colour(blobs, &binary, rgb, min_area_px);
            }
            let blobs = match (params.split_touching, rgb) {
                (SplitTouching::On, Some(rgb)) => {
                    // On the depth route a colour boundary cuts only where the depth changes across it too.
                    let window_depth: Option<Vec<f32>> = input.depth.map(|d| {
                        let w = segmented.window;
                        (0..w.height)
                            .flat_map(|y| (0..w.width).map(move |x| (x, y)))
                            .map(|(x, y)| d.frame.z_m[((w.y0 + y) * d.frame.width + w.x0 + x) as usize])
                            .collect()
                    });
                    let blobs = colour_split::split_by_colour(
                        blobs,
                        &binary,
                        &rgb,
                        params.blur_sigma,
                        min_area_px,
                        window_depth.as_deref(),
                    );
                    split::split_touching(blobs, &binary, min_area_px)
                }
                (SplitTouching::On, None) => split::split_touching(blobs, &binary, min_area_px),
                (SplitTouching::Off, _) => blobs,
            };
            blobs.into_iter().map(|blob| (blob, None)).collect()
        }
        Err(reason) => {
            warnings.push(Warning::new("no_object_found", reason));
            let mut found = Found::nothing(warnings, segmented.threshold);
            found.support_plane = support_plane;
            return Ok(found);
        }
    };
    let mut found = objects::select(
        candidates,
        segmented.window,
        source,
        params,
        warnings,
        width,
        height,
    );
    found.threshold = segmented.threshold;
    found.support_plane = support_plane;
    Ok(found)
}

/// The colour routes inside the roi: against the empty scene when there is one, else against the
/// model of the support surface.
fn colour_mask(
    picture: &Picture,
    background: Option<&RgbImage>,
    params: &PlanParams,
) -> Result<BinaryOutcome, InputError> {
    let (width, height) = picture.rgb.dimensions();
    let mut warnings = Vec::new();
    let window = Window::resolve(params.roi, width, height, &mut warnings)?;
    let settings = surface::SurfaceSettings::from(params);
    let rgb = window.crop(&picture.rgb);
    let outcome = match background {
        Some(b) => reference::reference_mask(&rgb, &window.crop(b), &settings)?,
        None => surface::surface_mask(&rgb, &settings),
    };
    warnings.extend(outcome.warnings);
    Ok(BinaryOutcome {
        binary: Ok(outcome.mask),
        window,
        threshold: None,
        warnings,
    })
}

/// The depth route inside the roi: what stands on the frame's support plane, and the plane.
fn depth_route(
    input: DepthInput<'_>,
    rgb: &RgbImage,
    params: &PlanParams,
) -> Result<(BinaryOutcome, Option<crate::geometry::plane::Plane>), InputError> {
    let (width, height) = (input.frame.width, input.frame.height);
    let mut warnings = Vec::new();
    let window = Window::resolve(params.roi, width, height, &mut warnings)?;
    let mut outcome = depth::depth_mask(
        input.frame,
        &input.camera,
        &input.settings,
        Some(rgb),
        params.at.map(<[u32; 2]>::from),
        input.dropouts,
    );
    if let Some(empty) = input.background {
        depth_background::keep_in_front(
            &mut outcome.mask,
            input.frame,
            empty,
            &input.camera,
            input.settings.min_height_m,
        );
    }
    warnings.extend(outcome.warnings);
    let mask = Mask::from_fn(window.width, window.height, |x, y| {
        outcome
            .mask
            .get(i64::from(window.x0 + x), i64::from(window.y0 + y))
    });
    let outcome_binary = BinaryOutcome {
        binary: Ok(mask),
        window,
        threshold: None,
        warnings,
    };
    Ok((outcome_binary, outcome.plane))
}
