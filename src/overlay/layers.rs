//! The overlay's layers, bottom to top: one function per kind of mark, each with its legend entry.
//!
//! A layer draws one part of the plan from the [`GraspDatabase`] and returns how many items it drew;
//! the legend lists exactly the layers that drew something, each with its swatch, its label and,
//! if it has one, its count. Adding a layer is one draw function and one [`Layer`] entry in
//! [`LAYERS`] (its place in the list is its drawing order); a count that belongs to no layer is one
//! [`Tally`] entry in [`TALLIES`]. A new kind of legend mark is one [`Swatch`] variant, drawn in
//! `legend.rs`.

use super::ObjectView;
use super::canvas::{Canvas, PixelRect};
use super::grasp_layers::{
    OTHER_RANGE_WEIGHT, TOP_RANGE_WEIGHT, draw_best_grasps, draw_cones, draw_focus, draw_jaws, draw_own_best,
};
use super::labels::{Label, bbox_rect, best_label_rect, covered_area_px};
use super::palette::{
    BLACK, BLUE, BLUISH_GREEN, GREY, ORANGE, REDDISH_PURPLE, SKY_BLUE, VERMILLION, WHITE, YELLOW,
};
use crate::database::{GraspDatabase, SceneObject};
use crate::geometry::Point2;
use crate::polygon::Segment;
use crate::regions::ExclusionReason;
use image::Rgb;

/// Stroke widths as multiples of [`super::canvas::Style::line_width_px`]: the thicker, the more a
/// mark matters to the grasp, so regions dominate and the contour stays in the background.
pub const CONTOUR_WEIGHT: f64 = 1.0;
pub const EXCLUDED_WEIGHT: f64 = 2.0;
pub const REGION_WEIGHT: f64 = 3.0;

/// Opacity of the dark box behind segment numbers.
const LABEL_BOX_ALPHA: f64 = 0.6;

/// How a layer looks in the legend.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Swatch {
    /// A short horizontal stroke, `weight` times the thinnest line.
    Stroke { weight: f64 },
    /// A convex-vertex dot.
    Dot,
    /// A reflex-vertex square.
    Square,
    /// The centre-of-mass cross.
    Cross,
    /// A sample segment number.
    Number,
    /// A small friction cone, filled and outlined.
    Cone,
    /// The focus marker.
    Focus,
    /// Two jaw pads facing each other.
    Jaw,
}

/// Draws one layer in `colour`; returns the number of items drawn (0 keeps it out of the legend).
pub type DrawLayer = fn(&mut Canvas, &ObjectView<'_>, Rgb<u8>) -> usize;

pub struct Layer {
    /// Legend text; short, since the legend sits on the picture.
    pub label: &'static str,
    pub colour: Rgb<u8>,
    pub swatch: Swatch,
    pub draw: DrawLayer,
    /// The number the legend shows beside the label, if any.
    pub count: Option<Count>,
}

/// A number from the database shown in the legend.
pub type Count = fn(&GraspDatabase) -> usize;

/// `f` summed over the objects.
fn total(db: &GraspDatabase, f: impl Fn(&SceneObject) -> usize) -> usize {
    db.objects.iter().map(f).sum()
}

/// Every layer, in drawing order (later ones on top). The vertex markers are kept small so that a
/// segment shorter than 2 fr still shows between the markers at its two ends.
pub const LAYERS: &[Layer] = &[
    Layer {
        label: "contour",
        colour: SKY_BLUE,
        swatch: Swatch::Stroke {
            weight: CONTOUR_WEIGHT,
        },
        draw: draw_contour,
        count: None,
    },
    Layer {
        label: "objects",
        colour: SKY_BLUE,
        swatch: Swatch::Number,
        draw: draw_object_ids,
        count: Some(|db: &GraspDatabase| db.objects.len()),
    },
    Layer {
        label: "regions",
        colour: BLUISH_GREEN,
        swatch: Swatch::Stroke {
            weight: REGION_WEIGHT,
        },
        draw: draw_regions,
        count: Some(|db: &GraspDatabase| total(db, |o| o.regions.len())),
    },
    Layer {
        label: "too short",
        colour: YELLOW,
        swatch: Swatch::Stroke {
            weight: EXCLUDED_WEIGHT,
        },
        draw: draw_too_short,
        count: Some(|db: &GraspDatabase| total(db, |o| excluded_count(o, ExclusionReason::TooShort))),
    },
    Layer {
        label: "unreachable",
        colour: REDDISH_PURPLE,
        swatch: Swatch::Stroke {
            weight: EXCLUDED_WEIGHT,
        },
        draw: draw_unreachable,
        count: Some(|db: &GraspDatabase| total(db, |o| excluded_count(o, ExclusionReason::Unreachable))),
    },
    Layer {
        label: "picture edge",
        colour: GREY,
        swatch: Swatch::Stroke {
            weight: EXCLUDED_WEIGHT,
        },
        draw: draw_picture_edge,
        count: Some(|db: &GraspDatabase| total(db, |o| excluded_count(o, ExclusionReason::PictureEdge))),
    },
    Layer {
        label: "convex",
        colour: WHITE,
        swatch: Swatch::Dot,
        draw: draw_convex_vertices,
        count: Some(|db: &GraspDatabase| total(db, |o| vertices_of_kind(o, false).count())),
    },
    Layer {
        label: "reflex",
        colour: VERMILLION,
        swatch: Swatch::Square,
        draw: draw_reflex_vertices,
        count: Some(|db: &GraspDatabase| total(db, |o| vertices_of_kind(o, true).count())),
    },
    Layer {
        label: "centroid",
        colour: ORANGE,
        swatch: Swatch::Cross,
        draw: draw_centre_of_mass,
        count: None,
    },
    Layer {
        label: "segments",
        colour: WHITE,
        swatch: Swatch::Number,
        draw: draw_segment_ids,
        count: Some(|db: &GraspDatabase| total(db, |o| o.segments.len())),
    },
    Layer {
        label: "cones",
        colour: BLUE,
        swatch: Swatch::Cone,
        draw: draw_cones,
        count: None,
    },
    Layer {
        label: "focus",
        colour: BLUE,
        swatch: Swatch::Focus,
        draw: draw_focus,
        count: None,
    },
    Layer {
        label: "jaws",
        colour: WHITE,
        swatch: Swatch::Jaw,
        draw: draw_jaws,
        count: Some(|db: &GraspDatabase| db.best.iter().filter(|b| b.grasp.contacts.len() == 2).count()),
    },
    Layer {
        label: "own best",
        colour: GREY,
        swatch: Swatch::Stroke {
            weight: OTHER_RANGE_WEIGHT,
        },
        draw: draw_own_best,
        count: Some(own_best_count),
    },
    Layer {
        label: "best grasps",
        colour: WHITE,
        swatch: Swatch::Stroke {
            weight: TOP_RANGE_WEIGHT,
        },
        draw: draw_best_grasps,
        count: Some(|db: &GraspDatabase| db.best.len()),
    },
];

/// Objects that show their own best grasp: those with a valid grasp but none of the scene's best.
fn own_best_count(db: &GraspDatabase) -> usize {
    db.objects
        .iter()
        .filter(|o| !o.grasps.best.is_empty() && db.best.iter().all(|b| b.object != o.id))
        .count()
}

/// A number shown under the legend entries as "label count", when `shown` says it tells something.
pub struct Tally {
    pub label: &'static str,
    pub count: Count,
    pub shown: fn(&GraspDatabase) -> bool,
}

fn always(_: &GraspDatabase) -> bool {
    true
}

/// Counts that belong to no single layer, listed under the layers: the scene's objects that are
/// not drawn (found beyond those planned, dropped at the border) when there are any, then the
/// sums over the objects.
pub const TALLIES: &[Tally] = &[
    Tally {
        label: "found",
        count: |db: &GraspDatabase| db.counts.objects_found,
        shown: |db: &GraspDatabase| db.counts.objects_found != db.objects.len(),
    },
    Tally {
        label: "at border",
        count: |db: &GraspDatabase| db.counts.border_dropped,
        shown: |db: &GraspDatabase| db.counts.border_dropped > 0,
    },
    Tally {
        label: "excluded",
        count: |db: &GraspDatabase| total(db, |o| o.excluded_segments.len()),
        shown: always,
    },
    Tally {
        label: "triplets",
        count: |db: &GraspDatabase| db.counts.triplets,
        shown: |db: &GraspDatabase| db.params.fingers != 2,
    },
    Tally {
        label: "pairs",
        count: |db: &GraspDatabase| db.counts.pairs,
        shown: |db: &GraspDatabase| db.params.fingers == 2,
    },
    Tally {
        label: "valid",
        count: |db: &GraspDatabase| db.counts.valid,
        shown: always,
    },
    Tally {
        label: "rejected",
        count: |db: &GraspDatabase| db.counts.rejected,
        shown: always,
    },
];

fn excluded_count(db: &SceneObject, reason: ExclusionReason) -> usize {
    db.excluded_segments.iter().filter(|e| e.reason == reason).count()
}

/// The segment numbered `id`: normally at index `id`, otherwise searched for.
pub fn segment_with_id(db: &SceneObject, id: usize) -> Option<&Segment> {
    match db.segments.get(id) {
        Some(s) if s.id == id => Some(&s.item),
        _ => db.segments.iter().find(|s| s.id == id).map(|s| &s.item),
    }
}

fn draw_contour(canvas: &mut Canvas, view: &ObjectView<'_>, colour: Rgb<u8>) -> usize {
    let db = view.object;
    let vertices = &db.contour.vertices;
    if vertices.len() < 2 {
        return 0;
    }
    let width_px = canvas.style.stroke_px(CONTOUR_WEIGHT);
    canvas.polygon_haloed(vertices, width_px, colour);
    vertices.len()
}

/// The object's id (`#3`) in a dark box beside its bounding box: just above it, left-aligned, when
/// that covers no object's box and no label already drawn; else the first free spot of
/// [`id_spots`]; else the least covering one. Objects' boxes and labels are what it must not hide:
/// an id over a neighbour would name the wrong object.
fn draw_object_ids(canvas: &mut Canvas, view: &ObjectView<'_>, colour: Rgb<u8>) -> usize {
    let o = view.object;
    let label = Label::new(format!("#{}", o.id), &canvas.style);
    let (w, h) = label.box_size_px();
    let (width, height) = (canvas.width(), canvas.height());
    // Its own box too: a spot moved inside the picture must not land on the object.
    let boxes: Vec<PixelRect> = view
        .scene
        .objects
        .iter()
        .map(|other| bbox_rect(other.features.bbox))
        .collect();
    let covered = |rect: &PixelRect| covered_area_px(rect, &boxes) + covered_area_px(rect, &canvas.labels);
    let mut best: Option<(i64, PixelRect)> = None;
    // Clear of the vertex dots and the contour's halo on the box's edge.
    let gap_px = (canvas.style.dot_radius_px() + canvas.style.halo_px()).ceil() as i64;
    for (x, y) in id_spots(o, w, h, gap_px) {
        let rect = PixelRect::new(x, y, w, h).shifted_inside(width, height);
        let c = covered(&rect);
        if best.is_none_or(|(least, _)| c < least) {
            best = Some((c, rect));
        }
        if c == 0 {
            break;
        }
    }
    let Some((_, rect)) = best else { return 0 };
    canvas.shade(rect, BLACK, LABEL_BOX_ALPHA);
    label.draw(canvas, rect, colour);
    canvas.labels.push(rect);
    1
}

/// Top-left corners tried for a `w` x `h` id box beside object `o`, best first: above the middle
/// of its topmost vertices (on a slanted object the box's corner can be far from the object),
/// then above its box (left-aligned, then right-aligned), below it (the same), then beside its top
/// left and right. `gap_px` of the dimmed image separate the box from the object's.
fn id_spots(o: &SceneObject, w: i64, h: i64, gap_px: i64) -> [(i64, i64); 7] {
    let [x0, y0, x1, y1] = o.features.bbox.map(i64::from);
    let (above, below) = (y0 - h - gap_px, y1 + gap_px);
    let vertices = &o.contour.vertices;
    let top_y = vertices.iter().map(|v| v.y).fold(f64::INFINITY, f64::min);
    let (left, right) = vertices
        .iter()
        .filter(|v| v.y <= top_y + 0.5)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, r), v| {
            (l.min(v.x), r.max(v.x))
        });
    let middle = if left.is_finite() && right.is_finite() {
        // Clamped to the box first: far-off coordinates saturate.
        ((left + right) / 2.0).clamp(x0 as f64, x1 as f64).round() as i64
    } else {
        x0 + w / 2
    };
    [
        (middle - w / 2, above),
        (x0, above),
        (x1 - w, above),
        (x0, below),
        (x1 - w, below),
        (x0 - w - gap_px, y0),
        (x1 + gap_px, y0),
    ]
}

fn draw_excluded(canvas: &mut Canvas, db: &SceneObject, colour: Rgb<u8>, reason: ExclusionReason) -> usize {
    let width_px = canvas.style.stroke_px(EXCLUDED_WEIGHT);
    let mut drawn = 0;
    for excluded in db.excluded_segments.iter().filter(|e| e.reason == reason) {
        if let Some(s) = segment_with_id(db, excluded.segment) {
            canvas.stroke_haloed(s.start, s.end, width_px, colour);
            drawn += 1;
        }
    }
    drawn
}

fn draw_too_short(canvas: &mut Canvas, view: &ObjectView<'_>, colour: Rgb<u8>) -> usize {
    let db = view.object;
    draw_excluded(canvas, db, colour, ExclusionReason::TooShort)
}

fn draw_unreachable(canvas: &mut Canvas, view: &ObjectView<'_>, colour: Rgb<u8>) -> usize {
    let db = view.object;
    draw_excluded(canvas, db, colour, ExclusionReason::Unreachable)
}

fn draw_picture_edge(canvas: &mut Canvas, view: &ObjectView<'_>, colour: Rgb<u8>) -> usize {
    let db = view.object;
    draw_excluded(canvas, db, colour, ExclusionReason::PictureEdge)
}

fn draw_regions(canvas: &mut Canvas, view: &ObjectView<'_>, colour: Rgb<u8>) -> usize {
    let db = view.object;
    let width_px = canvas.style.stroke_px(REGION_WEIGHT);
    for region in &db.regions {
        canvas.stroke_haloed(region.item.start, region.item.end, width_px, colour);
    }
    db.regions.len()
}

/// The vertices whose reflex flag is `reflex` (a missing flag counts as convex).
fn vertices_of_kind(db: &SceneObject, reflex: bool) -> impl Iterator<Item = Point2> + '_ {
    let flags = &db.contour.reflex;
    db.contour
        .vertices
        .iter()
        .enumerate()
        .filter(move |(i, _)| flags.get(*i).copied().unwrap_or(false) == reflex)
        .map(|(_, v)| *v)
}

fn draw_convex_vertices(canvas: &mut Canvas, view: &ObjectView<'_>, colour: Rgb<u8>) -> usize {
    let db = view.object;
    let radius_px = canvas.style.dot_radius_px();
    let mut drawn = 0;
    for v in vertices_of_kind(db, false) {
        canvas.disc_haloed(v, radius_px, colour);
        drawn += 1;
    }
    drawn
}

fn draw_reflex_vertices(canvas: &mut Canvas, view: &ObjectView<'_>, colour: Rgb<u8>) -> usize {
    let db = view.object;
    let half_side_px = canvas.style.square_half_side_px();
    let mut drawn = 0;
    for v in vertices_of_kind(db, true) {
        canvas.square_haloed(v, half_side_px, colour);
        drawn += 1;
    }
    drawn
}

fn draw_centre_of_mass(canvas: &mut Canvas, view: &ObjectView<'_>, colour: Rgb<u8>) -> usize {
    let db = view.object;
    let (arm_px, width_px) = (canvas.style.cross_arm_px(), canvas.style.cross_width_px());
    canvas.cross_haloed(db.features.centroid, arm_px, width_px, colour);
    1
}

fn draw_segment_ids(canvas: &mut Canvas, view: &ObjectView<'_>, colour: Rgb<u8>) -> usize {
    let db = view.object;
    let gap_px = canvas.style.stroke_px(REGION_WEIGHT) / 2.0 + canvas.style.halo_px();
    // Short segments have the least room, so they choose first; ties in contour order.
    let mut order: Vec<usize> = (0..db.segments.len()).collect();
    order.sort_by(|&i, &j| {
        db.segments[i]
            .item
            .length_px
            .total_cmp(&db.segments[j].item.length_px)
            .then(i.cmp(&j))
    });
    for i in order {
        let s = &db.segments[i];
        let label = Label::new(s.id.to_string(), &canvas.style);
        let rect = best_label_rect(canvas, view, s.id, &s.item, &label, gap_px, 0.0);
        canvas.shade(rect, BLACK, LABEL_BOX_ALPHA);
        label.draw(canvas, rect, colour);
        canvas.labels.push(rect);
    }
    db.segments.len()
}
