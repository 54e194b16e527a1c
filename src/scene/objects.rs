//! Objects from components: border rule, numbering by area, and the selection a request asks for.
//!
//! Ids are positions in the list of every object found, largest filled area first (ties by the
//! first pixel in raster order), so an object keeps its id whether a request plans all of them,
//! the largest, or the one under `at`.

use crate::decode::LabelImage;
use crate::error::Warning;
use crate::mask::Window;
use crate::mask::component::{Blob, components_filled};
use crate::params::{BorderObjects, Objects, PlanParams};
use std::collections::BTreeMap;

/// One object to plan: its id and its filled region in image coordinates.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FoundObject {
    pub id: usize,
    pub blob: Blob,
    /// The client's label value, when the object came from a label image.
    pub label: Option<u32>,
    /// The window (image coordinates) whose edge the object touches: the picture or roi cuts it
    /// there (`border_objects=keep`, a client's mask or labels).
    pub cut_by: Option<Window>,
}

/// The objects a request plans, and what the scene held besides.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Found {
    /// The objects selected for planning, by id.
    pub objects: Vec<FoundObject>,
    /// Every object found (at least `min_area_px`, after the border rule), planned or not.
    pub found: usize,
    /// Segmented components dropped because they touch the image's (or roi's) edge.
    pub border_dropped: usize,
    /// The grey threshold used (Otsu level), when one was used.
    pub threshold: Option<u8>,
    /// The plane the objects stand on, when they were found by depth.
    pub support_plane: Option<crate::geometry::plane::Plane>,
    pub warnings: Vec<Warning>,
}

impl Found {
    pub(crate) fn nothing(warnings: Vec<Warning>, threshold: Option<u8>) -> Self {
        Self {
            warnings,
            threshold,
            ..Self::default()
        }
    }
}

/// Where the candidate regions came from: the border rule applies to segmentation only (a client's
/// labels are its own decision).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    Client,
    Segmentation,
    /// Segmentation of a depth frame (the RGB-D and stereo routes): its own smallest object.
    Depth,
}

/// One candidate per distinct non-zero label in the window: its largest piece (holes filled),
/// window coordinates. A label in several pieces warns `label_split`.
pub(crate) fn label_blobs(
    labels: &LabelImage,
    window: &Window,
    params: &PlanParams,
    warnings: &mut Vec<Warning>,
) -> Vec<(Blob, Option<u32>)> {
    let iw = labels.width as usize;
    // Bounding boxes per label, [x0, y0, x1, y1] inclusive, in window coordinates.
    let mut boxes: BTreeMap<u32, [u32; 4]> = BTreeMap::new();
    for wy in 0..window.height {
        let row =
            &labels.labels[(window.y0 + wy) as usize * iw + window.x0 as usize..][..window.width as usize];
        let mut wx = 0usize;
        while wx < row.len() {
            let v = row[wx];
            let run = row[wx..].iter().take_while(|&&u| u == v).count();
            if v != 0 {
                let (x0, x1) = (wx as u32, (wx + run - 1) as u32);
                boxes
                    .entry(v)
                    .and_modify(|b| *b = [b[0].min(x0), b[1].min(wy), b[2].max(x1), b[3].max(wy)])
                    .or_insert([x0, wy, x1, wy]);
            }
            wx += run;
        }
    }
    let mut out = Vec::new();
    for (value, [x0, y0, x1, y1]) in boxes {
        let crop = crate::mask::Mask::from_fn(x1 - x0 + 1, y1 - y0 + 1, |x, y| {
            labels.labels[(window.y0 + y0 + y) as usize * iw + (window.x0 + x0 + x) as usize] == value
        });
        // Every piece once: their number for the warning, the largest as the object.
        let pieces = components_filled(&crop, 1.0);
        let all_pieces = pieces.len();
        let Some(mut blob) = pieces
            .into_iter()
            .rev()
            .max_by_key(|b| b.filled_area_px)
            .filter(|b| b.filled_area_px as f64 >= params.min_area_in(window.width, window.height, false))
        else {
            continue;
        };
        if all_pieces > 1 {
            warnings.push(Warning::new(
                "label_split",
                format!(
                    "label {value} is in {all_pieces} separate pieces; its largest ({} px, holes filled) is the object",
                    blob.filled_area_px
                ),
            ));
        }
        blob.origin = (blob.origin.0 + x0, blob.origin.1 + y0);
        let (bx1, by1) = (
            blob.origin.0 + blob.mask.width(),
            blob.origin.1 + blob.mask.height(),
        );
        blob.touches_border =
            blob.origin.0 == 0 || blob.origin.1 == 0 || bx1 == window.width || by1 == window.height;
        out.push((blob, Some(value)));
    }
    out
}

/// Number the candidates (window coordinates) by area, apply the border rule and the request's
/// selection, and move them to image coordinates.
pub(crate) fn select(
    candidates: Vec<(Blob, Option<u32>)>,
    window: Window,
    source: Source,
    params: &PlanParams,
    mut warnings: Vec<Warning>,
    width: u32,
    height: u32,
) -> Found {
    let place = window.describe(width, height);
    let drop_border = source != Source::Client && params.border_objects == BorderObjects::Drop;
    let total = candidates.len();
    let mut kept: Vec<(Blob, Option<u32>)> = candidates
        .into_iter()
        .filter(|(b, _)| !(drop_border && b.touches_border))
        .collect();
    let border_dropped = total - kept.len();
    // Stable: equal areas keep raster order of their first pixels.
    kept.sort_by_key(|b| std::cmp::Reverse(b.0.filled_area_px));
    let mut objects: Vec<FoundObject> = kept
        .into_iter()
        .enumerate()
        .map(|(id, (mut blob, label))| {
            blob.origin = (blob.origin.0 + window.x0, blob.origin.1 + window.y0);
            let cut_by = blob.touches_border.then_some(window);
            FoundObject {
                id,
                blob,
                label,
                cut_by,
            }
        })
        .collect();
    let found = objects.len();
    if found == 0 {
        let from = match source {
            Source::Client => "the client mask has no object",
            Source::Segmentation | Source::Depth => "the segmentation found no object",
        };
        let border = if border_dropped > 0 {
            format!(
                " ({border_dropped} component(s) touching the edge were taken as background; \
                 border_objects=keep plans them)"
            )
        } else {
            String::new()
        };
        warnings.push(Warning::new(
            "no_object_found",
            format!(
                "{from} of at least min_area_px = {} px in {place}{border}",
                params.min_area_in(window.width, window.height, source == Source::Depth)
            ),
        ));
    }
    if let Some(at) = params.at {
        objects.retain(|o| o.blob.contains(at.x, at.y));
        if objects.is_empty() && found > 0 {
            warnings.push(Warning::new(
                "no_object_at",
                format!(
                    "no object covers the pixel at = {},{} ({found} object(s) found elsewhere)",
                    at.x, at.y
                ),
            ));
        }
    } else if params.objects == Objects::Largest {
        objects.truncate(1);
    } else if objects.len() > params.max_objects {
        warnings.push(Warning::new(
            "max_objects_reached",
            format!(
                "{} objects were found, over max_objects = {}: only the {} largest are planned",
                objects.len(),
                params.max_objects,
                params.max_objects
            ),
        ));
        objects.truncate(params.max_objects);
    }
    for o in &objects {
        if o.blob.touches_border {
            warnings.push(
                Warning::new(
                    "object_touches_border",
                    format!(
                        "object {} reaches the edge of {place}; its contour there follows that edge, \
                         not the object's outline, and its segments along the edge carry no grasping \
                         region (picture_edge)",
                        o.id
                    ),
                )
                .about(o.id),
            );
        }
    }
    Found {
        objects,
        found,
        border_dropped,
        threshold: None,
        support_plane: None,
        warnings,
    }
}
