//! The pipeline: image bytes to grasp database, the stages in the paper's order, each one timed.
//!
//! decode -> mask -> contour (trace + features) -> polygon -> regions -> grasps -> database. The only
//! errors are input errors ([`InputError`]); an image in which nothing can be planned gives a
//! database with empty lists and a warning that says why.

use crate::cancel::Cancel;
use crate::contour::{Contour, ObjectFeatures, object_features, trace_outer_boundary};
use crate::database::{
    ContourInfo, Counts, GraspDatabase, ImageInfo, ObjectInfo, Timings, Warning, numbered,
};
use crate::decode::{DecodeLimits, decode_gray};
use crate::error::InputError;
use crate::grasps::{ObjectFrame, plan_grasps_until};
use crate::mask::object_mask;
use crate::params::PlanParams;
use crate::polygon::{Polygon, approximate};
use crate::regions::{RegionSet, grasping_regions};
use crate::search::{Prunes, Solver};
use image::GrayImage;
use std::time::Instant;

/// A plan and the grey image it was made from (the overlay draws on it).
#[derive(Clone, Debug)]
pub struct Plan {
    pub gray: GrayImage,
    pub database: GraspDatabase,
}

/// Decode `image_bytes` (and an optional client mask of the same size) and plan.
pub fn plan_bytes(
    image_bytes: &[u8],
    mask_bytes: Option<&[u8]>,
    params: &PlanParams,
    limits: &DecodeLimits,
) -> Result<Plan, InputError> {
    let never = Cancel::default();
    plan_bytes_cancellable(image_bytes, mask_bytes, params, limits, &never)
        .map(|plan| plan.expect("a flag nobody raises never cancels"))
}

/// [`plan_bytes`] that gives up (`Ok(None)`) soon after `cancel` is raised.
pub fn plan_bytes_cancellable(
    image_bytes: &[u8],
    mask_bytes: Option<&[u8]>,
    params: &PlanParams,
    limits: &DecodeLimits,
    cancel: &Cancel,
) -> Result<Option<Plan>, InputError> {
    let started = Instant::now();
    let gray = decode_gray(image_bytes, limits)?;
    let client_mask = mask_bytes.map(|b| decode_gray(b, limits)).transpose()?;
    let decode_ms = elapsed_ms(started);
    let Some(mut database) = plan_gray_cancellable(&gray, client_mask.as_ref(), params, cancel)? else {
        return Ok(None);
    };
    database.timings_ms.decode = decode_ms;
    database.timings_ms.total += decode_ms;
    Ok(Some(Plan { gray, database }))
}

/// What the vision stages found: the object and its grasping regions, with their timings.
#[derive(Clone, Debug)]
pub struct Vision {
    pub image: ImageInfo,
    /// The traced object, or `None` when there is none (the warnings say why).
    pub object: Option<VisionObject>,
    pub timings: Timings,
    pub warnings: Vec<Warning>,
}

/// The object as the vision stages describe it.
#[derive(Clone, Debug)]
pub struct VisionObject {
    pub features: ObjectFeatures,
    pub contour: Contour,
    pub polygon: Polygon,
    pub regions: RegionSet,
    /// rho: the largest distance from the centre of mass to a polygon vertex, px.
    pub torque_scale_px: f64,
}

/// The vision stages (mask, contour, polygon, regions) on a decoded grey image.
pub fn vision(
    gray: &GrayImage,
    client_mask: Option<&GrayImage>,
    params: &PlanParams,
) -> Result<Vision, InputError> {
    let mut timings = Timings::default();
    let image = ImageInfo {
        width: gray.width(),
        height: gray.height(),
    };

    let stage = Instant::now();
    let outcome = object_mask(gray, client_mask, params)?;
    timings.mask = elapsed_ms(stage);
    let mut warnings = outcome.warnings;
    let nothing = |timings, warnings| Vision {
        image,
        object: None,
        timings,
        warnings,
    };
    let Some(object) = outcome.object else {
        return Ok(nothing(timings, warnings));
    };

    let stage = Instant::now();
    let contour = trace_outer_boundary(&object);
    let features = contour.as_ref().and_then(object_features);
    timings.contour = elapsed_ms(stage);
    let (Some(features), Some(contour)) = (features, contour) else {
        // The mask stage only returns non-empty objects; this keeps the invariant explicit.
        warnings.push(Warning::new("no_object_found", "the object mask is empty"));
        return Ok(nothing(timings, warnings));
    };

    let stage = Instant::now();
    let polygon = approximate(&contour, params.fit_tolerance_px, params.merge_angle_rad());
    timings.polygon = elapsed_ms(stage);
    if polygon.segments.len() < 3 {
        warnings.push(Warning::new(
            "no_polygon",
            format!(
                "the object ({} px, contour of {} points) is too small or thin for a polygon at \
                 fit_tolerance_px = {}",
                features.area_px,
                contour.len(),
                params.fit_tolerance_px
            ),
        ));
    }

    let stage = Instant::now();
    let regions = grasping_regions(&polygon, params.finger_radius_px);
    timings.regions = elapsed_ms(stage);
    if regions.regions.is_empty() && polygon.segments.len() >= 3 {
        warnings.push(Warning::new(
            "no_grasping_regions",
            format!(
                "no segment has room for a fingertip of radius {} px (all {} segments excluded)",
                params.finger_radius_px,
                polygon.segments.len()
            ),
        ));
    }
    let torque_scale_px = polygon
        .vertices
        .iter()
        .map(|v| v.distance(features.centroid))
        .fold(0.0, f64::max);
    Ok(Vision {
        image,
        object: Some(VisionObject {
            features,
            contour,
            polygon,
            regions,
            torque_scale_px,
        }),
        timings,
        warnings,
    })
}

/// Plan on an already decoded grey image (timings exclude decoding): the vision stages, then every
/// triplet of grasping regions.
pub fn plan_gray(
    gray: &GrayImage,
    client_mask: Option<&GrayImage>,
    params: &PlanParams,
) -> Result<GraspDatabase, InputError> {
    let never = Cancel::default();
    plan_gray_cancellable(gray, client_mask, params, &never)
        .map(|db| db.expect("a flag nobody raises never cancels"))
}

/// [`plan_gray`] that gives up (`Ok(None)`) soon after `cancel` is raised.
pub fn plan_gray_cancellable(
    gray: &GrayImage,
    client_mask: Option<&GrayImage>,
    params: &PlanParams,
    cancel: &Cancel,
) -> Result<Option<GraspDatabase>, InputError> {
    let started = Instant::now();
    let Vision {
        image,
        object,
        mut timings,
        mut warnings,
    } = vision(gray, client_mask, params)?;
    let Some(VisionObject {
        features,
        contour,
        polygon,
        regions: region_set,
        torque_scale_px,
    }) = object
    else {
        let mut db = GraspDatabase::empty(image, params.clone(), warnings);
        timings.total = elapsed_ms(started);
        db.timings_ms = timings;
        return Ok(Some(db));
    };

    let stage = Instant::now();
    let frame = ObjectFrame {
        com: features.centroid,
        rho: torque_scale_px,
        cone_length_px: params.cone_length_px.unwrap_or(features.major_axis_px / 5.0),
    };
    let Some(grasp_plan) = plan_grasps_until(
        &region_set.regions,
        frame,
        params,
        Solver::Dense,
        Prunes::On,
        cancel,
    ) else {
        return Ok(None);
    };
    timings.planning = elapsed_ms(stage);
    warnings.extend(grasp_plan.warnings);
    let counts = Counts {
        segments: polygon.segments.len(),
        regions: region_set.regions.len(),
        excluded_segments: region_set.excluded.len(),
        contour_points: contour.len(),
        triplets: grasp_plan.triplets,
        valid: grasp_plan.valid_total,
        valid_listed: grasp_plan.grasps.valid.len(),
        rejected: grasp_plan.rejected_total,
        rejected_listed: grasp_plan.grasps.rejected.len(),
        rejected_by_reason: grasp_plan.rejected_by_reason,
    };
    timings.total = elapsed_ms(started);
    Ok(Some(GraspDatabase {
        api_version: crate::database::API_VERSION,
        request_id: None,
        image,
        params: params.clone(),
        object: Some(ObjectInfo {
            features,
            torque_scale_px,
        }),
        contour: ContourInfo {
            vertices: polygon.vertices,
            reflex: polygon.reflex,
        },
        segments: numbered(polygon.segments),
        regions: numbered(region_set.regions),
        excluded_segments: region_set.excluded,
        grasps: grasp_plan.grasps,
        counts,
        timings_ms: timings,
        warnings,
    }))
}

fn elapsed_ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

/// A stereo plan: the left grey image, the database with its 3-D fields, and the disparity map.
#[derive(Clone, Debug)]
pub struct StereoPlan {
    pub gray: GrayImage,
    pub database: crate::database::StereoDatabase,
    pub disparity: crate::stereo::DisparityMap,
}

fn decode_pair(
    left: &[u8],
    right: &[u8],
    limits: &DecodeLimits,
) -> Result<(GrayImage, GrayImage), InputError> {
    let left = decode_gray(left, limits)?;
    let right = decode_gray(right, limits)?;
    crate::stereo::disparity::check_same_size(&left, &right)?;
    Ok((left, right))
}

/// The full-frame disparity of a rectified pair's bytes.
pub fn disparity_bytes(
    left: &[u8],
    right: &[u8],
    stereo: &crate::stereo::StereoParams,
    limits: &DecodeLimits,
) -> Result<crate::stereo::DisparityMap, InputError> {
    let (left, right) = decode_pair(left, right, limits)?;
    stereo.validate()?;
    crate::stereo::disparity_map(&left, &right, &stereo.disparity)
}

/// Decode a rectified pair and plan in 3-D: segment the left image, compute disparity on the
/// object's box plus a margin, fit its top plane, plan (with `finger_radius_m` converted to pixels
/// at the object's depth when given), and lift the contacts. `Ok(None)` when cancelled.
pub fn plan_stereo_bytes(
    left: &[u8],
    right: &[u8],
    calibration: &crate::stereo::Calibration,
    params: &PlanParams,
    stereo: &crate::stereo::StereoParams,
    limits: &DecodeLimits,
    cancel: &Cancel,
) -> Result<Option<StereoPlan>, InputError> {
    let started = Instant::now();
    let (left, right) = decode_pair(left, right, limits)?;
    let decode_ms = elapsed_ms(started);
    let Some((mut database, disparity)) =
        plan_stereo_gray(&left, &right, calibration, params, stereo, cancel)?
    else {
        return Ok(None);
    };
    database.stereo.timings_ms.decode = decode_ms;
    database.stereo.timings_ms.total += decode_ms;
    database.database.timings_ms.decode = decode_ms;
    database.database.timings_ms.total += decode_ms;
    Ok(Some(StereoPlan {
        gray: left,
        database,
        disparity,
    }))
}

/// [`plan_stereo_bytes`] on decoded images of the same size.
pub fn plan_stereo_gray(
    left: &GrayImage,
    right: &GrayImage,
    calibration: &crate::stereo::Calibration,
    params: &PlanParams,
    stereo: &crate::stereo::StereoParams,
    cancel: &Cancel,
) -> Result<Option<(crate::database::StereoDatabase, crate::stereo::DisparityMap)>, InputError> {
    use crate::database::{StereoDatabase, StereoInfo, StereoTimings};
    use crate::lift::{fit_plane, lift_grasps, object_points};
    crate::stereo::disparity::check_same_size(left, right)?;
    stereo.validate()?;
    let calibration = calibration.validated()?;
    let started = Instant::now();
    let mut timings = StereoTimings::default();
    let mut warnings = Vec::new();

    let stage = Instant::now();
    let seen = vision(left, None, params)?;
    timings.segmentation = elapsed_ms(stage);

    let stage = Instant::now();
    let (w, h) = left.dimensions();
    let mut disparity = crate::stereo::DisparityMap::invalid(w, h);
    let mut info = StereoInfo {
        calibration,
        params: stereo.clone(),
        disparity_roi: None,
        coverage: 0.0,
        object_pixels: 0,
        plane: None,
        depth_m: None,
        metres_per_px: None,
        major_axis_m: None,
        minor_axis_m: None,
        finger_radius_px: params.finger_radius_px,
        timings_ms: timings,
    };
    let mut plan_params = params.clone();
    if let Some(object) = &seen.object {
        let [x0, y0, x1, y1] = object.features.bbox;
        let m = stereo.roi_margin_px;
        let roi = crate::params::Roi {
            x0: x0.saturating_sub(m),
            y0: y0.saturating_sub(m),
            x1: x1.saturating_add(m).min(w),
            y1: y1.saturating_add(m).min(h),
        };
        info.disparity_roi = Some(roi.into());
        // Only measured disparities go into the plane fit and the coverage: the background fill
        // of /v1/disparity would put the background's depth inside the object.
        let measured = crate::stereo::DisparityParams {
            fill_invalid: false,
            ..stereo.disparity.clone()
        };
        disparity = crate::stereo::disparity_map_roi(left, right, &measured, roi)?;
        timings.disparity = elapsed_ms(stage);

        let stage = Instant::now();
        let (points, inside) = object_points(
            &disparity,
            &calibration,
            &object.contour.points,
            object.features.bbox,
        );
        info.object_pixels = inside;
        info.coverage = points.len() as f64 / inside.max(1) as f64;
        let mut depths: Vec<f64> = points.iter().map(|p| p.z).collect();
        depths.sort_by(f64::total_cmp);
        let plane = depths.get(depths.len() / 2).and_then(|&z| {
            // One pixel of disparity at the median depth: dZ = Z^2 / (f B).
            let tolerance_m = z * z / (calibration.fx * calibration.baseline_m);
            fit_plane(&points, tolerance_m, 200)
        });
        match plane {
            Some(plane) => {
                info.plane = Some(plane);
                if let Some(centre) = plane.intersect(&calibration, object.features.centroid) {
                    let mpp = centre.z / calibration.fx;
                    info.depth_m = Some(centre.z);
                    info.metres_per_px = Some(mpp);
                    info.major_axis_m = Some(object.features.major_axis_px * mpp);
                    info.minor_axis_m = Some(object.features.minor_axis_px * mpp);
                    if let Some(fr_m) = stereo.finger_radius_m {
                        plan_params.finger_radius_px = (fr_m / mpp).clamp(1e-3, 1e4);
                    }
                }
            }
            None => warnings.push(Warning::new(
                "no_top_plane",
                format!(
                    "no plane could be fitted to the object's {} stereo points (coverage {:.1} % of {} px): \
                     the 3-D fields are null",
                    points.len(),
                    100.0 * info.coverage,
                    inside
                ),
            )),
        }
        timings.lift = elapsed_ms(stage);
    } else {
        warnings.push(Warning::new(
            "no_top_plane",
            "no object was found in the left image",
        ));
    }
    if stereo.finger_radius_m.is_some() && info.metres_per_px.is_none() {
        warnings.push(Warning::new(
            "finger_radius_m_unused",
            format!(
                "finger_radius_m needs the object's depth, which is unknown: planned with finger_radius_px = {}",
                params.finger_radius_px
            ),
        ));
    }
    info.finger_radius_px = plan_params.finger_radius_px;

    let stage = Instant::now();
    let Some(mut database) = plan_gray_cancellable(left, None, &plan_params, cancel)? else {
        return Ok(None);
    };
    timings.planning = elapsed_ms(stage);
    let stage = Instant::now();
    if let Some(plane) = &info.plane {
        lift_grasps(&mut database.grasps, plane, &calibration);
    }
    timings.lift += elapsed_ms(stage);
    database.warnings.extend(warnings);
    timings.total = elapsed_ms(started);
    info.timings_ms = timings;
    Ok(Some((
        StereoDatabase {
            database,
            stereo: info,
        },
        disparity,
    )))
}
