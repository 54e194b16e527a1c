//! The pipeline: image bytes to grasp database, the stages in the paper's order, each one timed.
//!
//! decode -> scene (segmentation, the objects) -> per object, in parallel: contour (trace +
//! features) -> polygon -> regions -> grasps -> database (every object's plan and the scene's best
//! grasps). The only errors are input errors ([`InputError`]); an image in which nothing can be
//! planned gives a database with empty lists and a warning that says why.

use crate::cancel::Cancel;
use crate::closure::Contact;
use crate::contour::{Contour, ObjectFeatures, object_features, trace_outer_boundary};
use crate::database::{
    ContourInfo, Counts, GraspDatabase, ImageInfo, SceneCounts, SceneObject, Timings, Warning, numbered,
};
use crate::decode::{DecodeLimits, LabelImage, Picture, decode_gray, decode_labels, decode_picture};
use crate::error::InputError;
use crate::geometry::Vec2;
use crate::grasps::{GraspPlan, ObjectFrame, plan_grasps_until};
use crate::jaw_grasps::{PairCheck, plan_pairs_until};
use crate::lift::{DepthTolerance, DepthView, ObjectGeometry, ObjectOutline, Plane, SceneGeometry};
use crate::params::PlanParams;
use crate::polygon::{Polygon, approximate};
use crate::regions::{RegionSet, exclude_picture_edge, grasping_regions, segments_on_frame};
use crate::scene::{FoundObject, SceneInput, find_objects};
use crate::search::pair::Obstacle;
use crate::search::{Prunes, Solver};
use image::GrayImage;
use rayon::prelude::*;
use std::time::Instant;

/// A plan and the grey image it was made from (the overlay draws on it).
#[derive(Clone, Debug)]
pub struct Plan {
    pub gray: GrayImage,
    pub database: GraspDatabase,
}

/// The encoded parts of a plan request.
#[derive(Clone, Copy, Debug, Default)]
pub struct PlanBytes<'a> {
    pub image: &'a [u8],
    /// A client's binary mask or label image, the image's size.
    pub mask: Option<&'a [u8]>,
    /// A picture of the empty scene, the image's size.
    pub background: Option<&'a [u8]>,
}

/// Decode `image_bytes` (and an optional client mask of the same size) and plan.
pub fn plan_bytes(
    image_bytes: &[u8],
    mask_bytes: Option<&[u8]>,
    params: &PlanParams,
    limits: &DecodeLimits,
) -> Result<Plan, InputError> {
    let never = Cancel::default();
    let parts = PlanBytes {
        image: image_bytes,
        mask: mask_bytes,
        background: None,
    };
    plan_bytes_cancellable(parts, params, limits, &never)
        .map(|plan| plan.expect("a flag nobody raises never cancels"))
}

/// Decode the parts and plan; gives up (`Ok(None)`) soon after `cancel` is raised.
pub fn plan_bytes_cancellable(
    parts: PlanBytes<'_>,
    params: &PlanParams,
    limits: &DecodeLimits,
    cancel: &Cancel,
) -> Result<Option<Plan>, InputError> {
    let started = Instant::now();
    let picture = decode_picture(parts.image, limits)?;
    let labels = parts.mask.map(|b| decode_labels(b, limits)).transpose()?;
    let background = parts
        .background
        .map(|b| decode_picture(b, limits).map(|p| p.rgb))
        .transpose()?;
    let decode_ms = elapsed_ms(started);
    let input = SceneInput {
        picture: &picture,
        labels: labels.as_ref(),
        background: background.as_ref(),
        depth: None,
    };
    let database = plan_decoded(input, LiftSettings::default(), decode_ms, params, cancel)?;
    Ok(database.map(|database| Plan {
        gray: picture.gray,
        database,
    }))
}

/// [`plan_scene_lifted`] of decoded parts, with the decoding's time counted in the timings.
fn plan_decoded(
    input: SceneInput<'_>,
    lift: LiftSettings,
    decode_ms: f64,
    params: &PlanParams,
    cancel: &Cancel,
) -> Result<Option<GraspDatabase>, InputError> {
    let Some(mut database) = plan_scene_lifted(input, lift, params, cancel)? else {
        return Ok(None);
    };
    database.timings_ms.decode = decode_ms;
    database.timings_ms.total += decode_ms;
    Ok(Some(database))
}

/// The encoded parts of an RGB-D request.
#[derive(Clone, Copy, Debug)]
pub struct RgbdBytes<'a> {
    pub color: &'a [u8],
    /// 16-bit grey, `depth_scale_m` metres per unit, 0 = no data, registered to `color`.
    pub depth: &'a [u8],
    pub depth_scale_m: f64,
    pub camera: crate::geometry::camera::Pinhole,
    pub settings: crate::scene::depth::DepthSettings,
    /// The fingertip's radius, m: each object is planned with it in pixels at its depth.
    pub finger_radius_m: Option<f64>,
    /// A parallel jaw's stroke, m: each object is planned with it in pixels at its depth.
    pub max_opening_m: Option<f64>,
    /// A depth image of the empty scene (same camera, size and scale): only what stands in front
    /// of it is object.
    pub background: Option<&'a [u8]>,
}

/// Decode an RGB-D frame and plan the objects standing on its support surface.
pub fn plan_rgbd_cancellable(
    parts: RgbdBytes<'_>,
    params: &PlanParams,
    limits: &DecodeLimits,
    cancel: &Cancel,
) -> Result<Option<Plan>, InputError> {
    let started = Instant::now();
    let picture = decode_picture(parts.color, limits)?;
    let frame = crate::decode::decode_depth(parts.depth, parts.depth_scale_m, limits)?;
    let empty = parts
        .background
        .map(|b| crate::decode::decode_depth(b, parts.depth_scale_m, limits))
        .transpose()?;
    let decode_ms = elapsed_ms(started);
    let input = SceneInput {
        picture: &picture,
        labels: None,
        background: None,
        depth: Some(crate::scene::DepthInput {
            frame: &frame,
            camera: parts.camera,
            settings: parts.settings,
            background: empty.as_ref(),
            dropouts: crate::scene::dropout::Dropouts::Sensor,
        }),
    };
    let lift = LiftSettings {
        tolerance: DepthTolerance::RGBD,
        finger_radius_m: parts.finger_radius_m,
        max_opening_m: parts.max_opening_m,
    };
    let database = plan_decoded(input, lift, decode_ms, params, cancel)?;
    Ok(database.map(|database| Plan {
        gray: picture.gray,
        database,
    }))
}

/// What the vision stages found: the objects and their grasping regions, with their timings.
#[derive(Clone, Debug)]
pub struct Vision {
    pub image: ImageInfo,
    /// The objects selected for planning, by id (empty when there is none: the warnings say why).
    pub objects: Vec<VisionObject>,
    pub counts: SceneCounts,
    pub timings: Timings,
    pub warnings: Vec<Warning>,
    /// The plane the objects stand on, when they were found by depth.
    pub support_plane: Option<Plane>,
}

/// One object as the vision stages describe it.
#[derive(Clone, Debug)]
pub struct VisionObject {
    pub id: usize,
    pub label: Option<u32>,
    pub features: ObjectFeatures,
    pub contour: Contour,
    pub polygon: Polygon,
    pub regions: RegionSet,
    /// rho: the largest distance from the centre of mass to a polygon vertex, px.
    pub torque_scale_px: f64,
    /// The finger radius its regions were found with, px (`finger_radius_px`, or a metric radius
    /// at the object's depth).
    pub finger_radius_px: f64,
    /// The jaw stroke it is planned with, px (`max_opening_px`, or `max_opening_m` at its depth).
    pub max_opening_px: Option<f64>,
    /// The polygon's segments along the picture's (or roi's) edge, which carry no region.
    pub picture_edge_segments: Vec<usize>,
    /// This object's contour, polygon and regions stages, ms.
    pub timings: Timings,
    pub warnings: Vec<Warning>,
}

/// The vision stages: the scene's objects, then each one's contour, polygon and regions (in parallel).
pub fn vision(input: SceneInput<'_>, params: &PlanParams) -> Result<Vision, InputError> {
    let (width, height) = input.picture.gray.dimensions();
    let image = ImageInfo { width, height };
    let mut timings = Timings::default();
    let stage = Instant::now();
    let found = find_objects(input, params)?;
    timings.mask = elapsed_ms(stage);
    let objects: Vec<VisionObject> = found
        .objects
        .into_par_iter()
        .filter_map(|o| object_vision(o, params))
        .collect();
    for o in &objects {
        timings.contour += o.timings.contour;
        timings.polygon += o.timings.polygon;
        timings.regions += o.timings.regions;
    }
    Ok(Vision {
        image,
        counts: SceneCounts {
            objects_found: found.found,
            objects_planned: objects.len(),
            border_dropped: found.border_dropped,
            ..SceneCounts::default()
        },
        objects,
        timings,
        warnings: found.warnings,
        support_plane: found.support_plane,
    })
}

/// Contour, polygon and grasping regions of one object.
fn object_vision(found: FoundObject, params: &PlanParams) -> Option<VisionObject> {
    let FoundObject {
        id,
        blob,
        label,
        cut_by,
    } = found;
    let mut timings = Timings::default();
    let mut warnings = Vec::new();
    let stage = Instant::now();
    // The blob is cut to its box: trace there and move the boundary to image coordinates.
    let offset = Vec2::new(f64::from(blob.origin.0), f64::from(blob.origin.1));
    // Blobs are never empty, so neither are their contour and area.
    let mut contour = trace_outer_boundary(&blob.mask)?;
    contour.points.iter_mut().for_each(|p| *p = *p + offset);
    let features = object_features(&contour)?;
    timings.contour = elapsed_ms(stage);

    let stage = Instant::now();
    let polygon = approximate(&contour, params.fit_tolerance_px, params.merge_angle_rad());
    timings.polygon = elapsed_ms(stage);
    if polygon.segments.len() < 3 {
        warnings.push(
            Warning::new(
                "no_polygon",
                format!(
                    "object {id} ({} px, contour of {} points) is too small or thin for a polygon at \
                     fit_tolerance_px = {}",
                    features.area_px,
                    contour.len(),
                    params.fit_tolerance_px
                ),
            )
            .about(id),
        );
    }

    let stage = Instant::now();
    let picture_edge_segments = cut_by.map_or_else(Vec::new, |w| {
        let frame = [w.x0, w.y0, w.x0 + w.width, w.y0 + w.height].map(f64::from);
        // Fitted ends of a run of contour points on the edge stay within the fit's tolerance of it.
        segments_on_frame(&polygon, frame, params.fit_tolerance_px.max(1.0))
    });
    let regions = object_regions(
        id,
        &polygon,
        params.finger_radius_px,
        &picture_edge_segments,
        &mut warnings,
    );
    timings.regions = elapsed_ms(stage);
    let torque_scale_px = polygon
        .vertices
        .iter()
        .map(|v| v.distance(features.centroid))
        .fold(0.0, f64::max);
    Some(VisionObject {
        id,
        label,
        features,
        contour,
        polygon,
        regions,
        torque_scale_px,
        finger_radius_px: params.finger_radius_px,
        max_opening_px: params.max_opening_px,
        picture_edge_segments,
        timings,
        warnings,
    })
}

/// The grasping regions of object `id`'s polygon, warning when no segment has room for a finger.
fn object_regions(
    id: usize,
    polygon: &Polygon,
    finger_radius_px: f64,
    picture_edge_segments: &[usize],
    warnings: &mut Vec<Warning>,
) -> RegionSet {
    warnings.retain(|w| w.code != "no_grasping_regions");
    let mut regions = grasping_regions(polygon, finger_radius_px);
    exclude_picture_edge(&mut regions, picture_edge_segments);
    if regions.regions.is_empty() && polygon.segments.len() >= 3 {
        warnings.push(
            Warning::new(
                "no_grasping_regions",
                format!(
                    "no segment of object {id} has room for a fingertip of radius {finger_radius_px} px \
                     (all {} segments excluded)",
                    polygon.segments.len()
                ),
            )
            .about(id),
        );
    }
    regions
}

/// Plan on an already decoded grey image (timings exclude decoding), with an optional client mask
/// or label image in grey: the grey image stands for the colour too.
pub fn plan_gray(
    gray: &GrayImage,
    client_mask: Option<&GrayImage>,
    params: &PlanParams,
) -> Result<GraspDatabase, InputError> {
    let picture = Picture::from_gray(gray);
    let labels = client_mask.map(|m| LabelImage {
        width: m.width(),
        height: m.height(),
        labels: m.as_raw().iter().map(|&v| u32::from(v)).collect(),
    });
    let input = SceneInput {
        picture: &picture,
        labels: labels.as_ref(),
        background: None,
        depth: None,
    };
    let never = Cancel::default();
    plan_scene(input, params, &never).map(|db| db.expect("a flag nobody raises never cancels"))
}

/// How a plan with depth lifts its objects into 3-D.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LiftSettings {
    pub tolerance: DepthTolerance,
    /// The fingertip's radius, m: each object is planned with it in pixels at its depth.
    pub finger_radius_m: Option<f64>,
    /// A parallel jaw's stroke, m: each object is planned with it in pixels at its depth.
    pub max_opening_m: Option<f64>,
}

impl Default for LiftSettings {
    fn default() -> Self {
        Self {
            tolerance: DepthTolerance::RGBD,
            finger_radius_m: None,
            max_opening_m: None,
        }
    }
}

/// The vision stages, then every triplet of grasping regions of every object; `Ok(None)` when
/// cancelled. With depth, the objects are lifted into 3-D with the default [`LiftSettings`].
pub fn plan_scene(
    input: SceneInput<'_>,
    params: &PlanParams,
    cancel: &Cancel,
) -> Result<Option<GraspDatabase>, InputError> {
    plan_scene_lifted(input, LiftSettings::default(), params, cancel)
}

/// [`plan_scene`], and with depth each object measured ([`crate::lift`]: top plane, height, size,
/// its finger radius in pixels) before its grasps are planned, and its grasps lifted after.
pub fn plan_scene_lifted(
    input: SceneInput<'_>,
    lift: LiftSettings,
    params: &PlanParams,
    cancel: &Cancel,
) -> Result<Option<GraspDatabase>, InputError> {
    let started = Instant::now();
    let mut seen = vision(input, params)?;
    let view = input.depth.map(|d| DepthView {
        frame: d.frame,
        camera: d.camera,
        tolerance: lift.tolerance,
        min_height_m: d.settings.min_height_m,
    });
    let stage = Instant::now();
    let geometry = view.map(|view| measure_vision(&mut seen, &view, &lift));
    let measure_ms = elapsed_ms(stage);
    let support_plane = seen.support_plane;
    let checked = view
        .as_ref()
        .zip(geometry.as_deref())
        .map(|(view, objects)| PairsIn3d {
            view,
            objects,
            max_opening_m: lift.max_opening_m,
        });
    let Some(mut database) = plan_vision(seen, params, checked, cancel) else {
        return Ok(None);
    };
    if let (Some(view), Some(objects)) = (view, geometry) {
        let stage = Instant::now();
        lift_database(&mut database, &view, support_plane, objects, params.best);
        database.timings_ms.lift = Some(measure_ms + elapsed_ms(stage));
    }
    database.timings_ms.total = elapsed_ms(started);
    Ok(Some(database))
}

/// Measure every object of `seen` in 3-D (in parallel), find the grasping regions again of those
/// whose finger radius in pixels changes at their depth, and convert a metric jaw stroke to each
/// object's pixels.
pub fn measure_vision(seen: &mut Vision, view: &DepthView<'_>, lift: &LiftSettings) -> Vec<ObjectGeometry> {
    let support = seen.support_plane;
    seen.objects
        .par_iter_mut()
        .map(|o| {
            let outline = ObjectOutline {
                id: o.id,
                outline: &o.contour.points,
                bbox: o.features.bbox,
                centroid: o.features.centroid,
                major_axis_px: o.features.major_axis_px,
                minor_axis_px: o.features.minor_axis_px,
            };
            let geometry = crate::lift::measure_object(
                view,
                support.as_ref(),
                outline,
                lift.finger_radius_m,
                o.finger_radius_px,
            );
            if let (Some(opening_m), Some(m_per_px)) = (lift.max_opening_m, geometry.metres_per_px) {
                // At the object's scale, a first cut: a pair closing along the view's
                // foreshortened direction is longer in 3-D, which `lift::pair_in_3d` then checks.
                o.max_opening_px = Some(opening_m / m_per_px);
            }
            if geometry.finger_radius_px != o.finger_radius_px {
                let stage = Instant::now();
                o.finger_radius_px = geometry.finger_radius_px;
                o.regions = object_regions(
                    o.id,
                    &o.polygon,
                    o.finger_radius_px,
                    &o.picture_edge_segments,
                    &mut o.warnings,
                );
                o.timings.regions += elapsed_ms(stage);
            }
            geometry
        })
        .collect()
}

/// Lift every listed grasp of the database's objects with their geometry, rank the scene's best
/// again from the lifted lists, and attach the scene's 3-D part.
pub fn lift_database(
    database: &mut GraspDatabase,
    view: &DepthView<'_>,
    support_plane: Option<Plane>,
    mut geometry: Vec<ObjectGeometry>,
    best: usize,
) {
    // Objects without a polygon are not planned: their geometry goes with them.
    geometry.retain(|g| database.objects.iter().any(|o| o.id == g.id));
    database.objects.par_iter_mut().for_each(|object| {
        if let Some(g) = geometry.iter().find(|g| g.id == object.id) {
            crate::lift::lift_grasps(&mut object.grasps, view, support_plane.as_ref(), g);
        }
    });
    database.best = crate::database::scene_best(&database.objects, best);
    database.scene = Some(SceneGeometry {
        camera: view.camera,
        support_plane,
        objects: geometry,
    });
}

/// What a two-finger plan with depth checks each certified pair against
/// ([`crate::lift::pair_in_3d`]).
#[derive(Clone, Copy)]
pub struct PairsIn3d<'a> {
    pub view: &'a DepthView<'a>,
    /// The objects measured in 3-D, by id.
    pub objects: &'a [ObjectGeometry],
    /// The jaw's stroke, m.
    pub max_opening_m: Option<f64>,
}

/// Every object's grasps (in parallel), the objects' databases, and the scene's best grasps. Two
/// fingers close past the object's neighbours (their polygons are obstacles), and with depth each
/// certified pair must hold in 3-D (`in_3d`).
pub fn plan_vision(
    seen: Vision,
    params: &PlanParams,
    in_3d: Option<PairsIn3d<'_>>,
    cancel: &Cancel,
) -> Option<GraspDatabase> {
    let Vision {
        image,
        objects,
        mut counts,
        mut timings,
        mut warnings,
        support_plane,
    } = seen;
    // The neighbours' outlines, which only the two-finger sweep reads.
    let polygons: Vec<(usize, Vec<crate::geometry::Point2>)> = if params.fingers == 2 {
        objects
            .iter()
            .map(|o| (o.id, o.polygon.vertices.clone()))
            .collect()
    } else {
        Vec::new()
    };
    let planned: Vec<(VisionObject, GraspPlan, f64)> = objects
        .into_par_iter()
        .map(|o| {
            let stage = Instant::now();
            // An object measured in 3-D may have its own finger radius and jaw stroke in pixels.
            let own;
            let params = if o.finger_radius_px == params.finger_radius_px
                && o.max_opening_px == params.max_opening_px
            {
                params
            } else {
                own = PlanParams {
                    finger_radius_px: o.finger_radius_px,
                    max_opening_px: o.max_opening_px,
                    ..params.clone()
                };
                &own
            };
            let frame = ObjectFrame {
                com: o.features.centroid,
                rho: o.torque_scale_px,
                cone_length_px: params.cone_length_px.unwrap_or(o.features.major_axis_px / 5.0),
            };
            let plan = if params.fingers == 2 {
                let neighbours = polygons
                    .iter()
                    .filter(|(id, _)| *id != o.id)
                    .map(|(_, p)| p.as_slice());
                let object = Obstacle::new(&o.polygon.vertices).with_neighbours(neighbours);
                let geometry = in_3d.and_then(|c| Some((c, c.objects.iter().find(|g| g.id == o.id)?)));
                let check = geometry.map(|(c, g)| {
                    move |contacts: &[Contact; 2]| {
                        let support = support_plane.as_ref();
                        crate::lift::pair_in_3d(
                            c.view,
                            support,
                            g,
                            contacts,
                            params.friction,
                            c.max_opening_m,
                        )
                    }
                });
                let check = check.as_ref().map(|f| f as PairCheck);
                plan_pairs_until(&o.regions.regions, &object, frame, params, check, cancel)?
            } else {
                plan_grasps_until(
                    &o.regions.regions,
                    frame,
                    params,
                    Solver::Dense,
                    Prunes::On,
                    cancel,
                )?
            };
            Some((o, plan, elapsed_ms(stage)))
        })
        .collect::<Option<Vec<_>>>()?;
    let mut objects = Vec::with_capacity(planned.len());
    for (o, plan, planning_ms) in planned {
        timings.planning += planning_ms;
        warnings.extend(o.warnings);
        warnings.extend(plan.warnings.into_iter().map(|w| w.about(o.id)));
        counts.triplets += plan.triplets;
        counts.pairs += plan.pairs;
        counts.valid += plan.valid_total;
        counts.rejected += plan.rejected_total;
        objects.push(SceneObject {
            id: o.id,
            label: o.label,
            counts: Counts {
                segments: o.polygon.segments.len(),
                regions: o.regions.regions.len(),
                excluded_segments: o.regions.excluded.len(),
                contour_points: o.contour.len(),
                triplets: plan.triplets,
                pairs: plan.pairs,
                valid: plan.valid_total,
                valid_listed: plan.grasps.valid.len(),
                rejected: plan.rejected_total,
                rejected_listed: plan.grasps.rejected.len(),
                rejected_by_reason: plan.rejected_by_reason,
            },
            features: o.features,
            torque_scale_px: o.torque_scale_px,
            contour: ContourInfo {
                vertices: o.polygon.vertices,
                reflex: o.polygon.reflex,
            },
            segments: numbered(o.polygon.segments),
            regions: numbered(o.regions.regions),
            excluded_segments: o.regions.excluded,
            grasps: plan.grasps,
        });
    }
    let best = crate::database::scene_best(&objects, params.best);
    Some(GraspDatabase {
        api_version: crate::database::API_VERSION,
        request_id: None,
        image,
        params: params.clone(),
        objects,
        best,
        counts,
        timings_ms: timings,
        warnings,
        scene: None,
    })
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

/// Decode a rectified pair and plan in 3-D: the disparity of the whole frame (or of `roi` and a
/// margin), its depth, the objects standing on the support plane, each planned (with
/// `finger_radius_m` converted to pixels at its depth when given) and lifted. `Ok(None)` when
/// cancelled.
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
    crate::stereo::disparity::check_same_size(left, right)?;
    stereo.validate()?;
    let calibration = calibration.validated()?;
    let started = Instant::now();
    let mut timings = StereoTimings::default();

    let stage = Instant::now();
    let (w, h) = left.dimensions();
    let roi = match params.roi {
        Some(r) => {
            let m = stereo.roi_margin_px;
            crate::params::Roi {
                x0: r.x0.saturating_sub(m).min(w),
                y0: r.y0.saturating_sub(m).min(h),
                x1: r.x1.saturating_add(m).min(w),
                y1: r.y1.saturating_add(m).min(h),
            }
        }
        None => crate::params::Roi {
            x0: 0,
            y0: 0,
            x1: w,
            y1: h,
        },
    };
    // Only measured disparities become depth: the background fill of /v1/disparity would stand
    // the background's depth inside the objects.
    let measured = crate::stereo::DisparityParams {
        fill_invalid: false,
        ..stereo.disparity.clone()
    };
    let disparity = crate::stereo::disparity_map_roi(left, right, &measured, roi)?;
    let frame = crate::stereo::depth_frame(&disparity, &calibration);
    timings.disparity = elapsed_ms(stage);

    let picture = Picture::from_gray(left);
    let input = SceneInput {
        picture: &picture,
        labels: None,
        background: None,
        depth: Some(crate::scene::DepthInput {
            frame: &frame,
            camera: calibration.pinhole(),
            settings: stereo.depth.settings()?,
            background: None,
            dropouts: crate::scene::dropout::Dropouts::Unmatched,
        }),
    };
    let lift = LiftSettings {
        tolerance: DepthTolerance::stereo(calibration.fx, calibration.baseline_m),
        finger_radius_m: stereo.depth.finger_radius_m,
        max_opening_m: stereo.depth.max_opening_m,
    };
    let Some(mut database) = plan_scene_lifted(input, lift, params, cancel)? else {
        return Ok(None);
    };
    let t = database.timings_ms;
    timings.segmentation = t.mask + t.contour + t.polygon + t.regions;
    timings.lift = t.lift.unwrap_or(0.0);
    timings.planning = t.planning;
    // The stereo part describes the first planned object (the largest, or the one under `at`), as
    // the scene part describes every one.
    let first = database.scene.as_ref().and_then(|s| s.objects.first()).cloned();
    let mut info = StereoInfo {
        calibration,
        params: stereo.clone(),
        disparity_roi: Some(roi.into()),
        coverage: first.as_ref().map_or(0.0, |g| g.coverage),
        object_pixels: first.as_ref().map_or(0, |g| g.pixels),
        plane: first.as_ref().and_then(|g| g.top_plane),
        depth_m: first.as_ref().and_then(|g| g.depth_m),
        metres_per_px: first.as_ref().and_then(|g| g.metres_per_px),
        major_axis_m: first.as_ref().and_then(|g| g.major_axis_m),
        minor_axis_m: first.as_ref().and_then(|g| g.minor_axis_m),
        finger_radius_px: first
            .as_ref()
            .map_or(params.finger_radius_px, |g| g.finger_radius_px),
        timings_ms: timings,
    };
    if let Some(g) = &first
        && g.top_plane.is_none()
    {
        database.warnings.push(
            Warning::new(
                "no_top_plane",
                format!(
                    "no plane could be fitted to object {}'s {} stereo points (coverage {:.1} % of {} px): \
                     its contacts are lifted by their local depth alone",
                    g.id,
                    g.depth_pixels,
                    100.0 * g.coverage,
                    g.pixels
                ),
            )
            .about(g.id),
        );
    }
    if stereo.depth.finger_radius_m.is_some() && info.metres_per_px.is_none() {
        database.warnings.push(Warning::new(
            "finger_radius_m_unused",
            format!(
                "finger_radius_m needs an object's depth, which is unknown: planned with finger_radius_px = {}",
                params.finger_radius_px
            ),
        ));
    }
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
