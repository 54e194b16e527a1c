//! The overlay's layers, bottom to top: one function per kind of mark, each with its legend entry.
//!
//! A layer draws one part of the plan from the [`GraspDatabase`] and returns how many items it drew;
//! the legend lists exactly the layers that drew something, each with its swatch, its label and,
//! if it has one, its count. Adding a layer is one draw function and one [`Layer`] entry in
//! [`LAYERS`] (its place in the list is its drawing order); a count that belongs to no layer is one
//! [`Tally`] entry in [`TALLIES`]. A new kind of legend mark is one [`Swatch`] variant, drawn in
//! `legend.rs`.

use super::canvas::Canvas;
use super::grasp_layers::{TOP_RANGE_WEIGHT, draw_best_grasps, draw_cones, draw_focus};
use super::labels::{Label, best_label_rect};
use super::palette::{
    BLACK, BLUE, BLUISH_GREEN, ORANGE, REDDISH_PURPLE, SKY_BLUE, VERMILLION, WHITE, YELLOW,
};
use crate::database::GraspDatabase;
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
}

/// Draws one layer in `colour`; returns the number of items drawn (0 keeps it out of the legend).
pub type DrawLayer = fn(&mut Canvas, &GraspDatabase, Rgb<u8>) -> usize;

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
        label: "regions",
        colour: BLUISH_GREEN,
        swatch: Swatch::Stroke {
            weight: REGION_WEIGHT,
        },
        draw: draw_regions,
        count: Some(|db: &GraspDatabase| db.regions.len()),
    },
    Layer {
        label: "too short",
        colour: YELLOW,
        swatch: Swatch::Stroke {
            weight: EXCLUDED_WEIGHT,
        },
        draw: draw_too_short,
        count: Some(|db: &GraspDatabase| excluded_count(db, ExclusionReason::TooShort)),
    },
    Layer {
        label: "unreachable",
        colour: REDDISH_PURPLE,
        swatch: Swatch::Stroke {
            weight: EXCLUDED_WEIGHT,
        },
        draw: draw_unreachable,
        count: Some(|db: &GraspDatabase| excluded_count(db, ExclusionReason::Unreachable)),
    },
    Layer {
        label: "convex",
        colour: WHITE,
        swatch: Swatch::Dot,
        draw: draw_convex_vertices,
        count: Some(|db: &GraspDatabase| vertices_of_kind(db, false).count()),
    },
    Layer {
        label: "reflex",
        colour: VERMILLION,
        swatch: Swatch::Square,
        draw: draw_reflex_vertices,
        count: Some(|db: &GraspDatabase| vertices_of_kind(db, true).count()),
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
        count: Some(|db: &GraspDatabase| db.segments.len()),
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
        label: "best grasps",
        colour: WHITE,
        swatch: Swatch::Stroke {
            weight: TOP_RANGE_WEIGHT,
        },
        draw: draw_best_grasps,
        count: Some(|db: &GraspDatabase| db.grasps.best.len()),
    },
];

/// A number shown under the legend entries as "label count".
pub struct Tally {
    pub label: &'static str,
    pub count: Count,
}

/// Counts that belong to no single layer, listed under the layers.
pub const TALLIES: &[Tally] = &[
    Tally {
        label: "excluded",
        count: |db: &GraspDatabase| db.excluded_segments.len(),
    },
    Tally {
        label: "triplets",
        count: |db: &GraspDatabase| db.counts.triplets,
    },
    Tally {
        label: "valid",
        count: |db: &GraspDatabase| db.counts.valid,
    },
    Tally {
        label: "rejected",
        count: |db: &GraspDatabase| db.counts.rejected,
    },
];

fn excluded_count(db: &GraspDatabase, reason: ExclusionReason) -> usize {
    db.excluded_segments.iter().filter(|e| e.reason == reason).count()
}

/// The segment numbered `id`: normally at index `id`, otherwise searched for.
pub fn segment_with_id(db: &GraspDatabase, id: usize) -> Option<&Segment> {
    match db.segments.get(id) {
        Some(s) if s.id == id => Some(&s.item),
        _ => db.segments.iter().find(|s| s.id == id).map(|s| &s.item),
    }
}

fn draw_contour(canvas: &mut Canvas, db: &GraspDatabase, colour: Rgb<u8>) -> usize {
    let vertices = &db.contour.vertices;
    if vertices.len() < 2 {
        return 0;
    }
    let width_px = canvas.style.stroke_px(CONTOUR_WEIGHT);
    canvas.polygon_haloed(vertices, width_px, colour);
    vertices.len()
}

fn draw_excluded(canvas: &mut Canvas, db: &GraspDatabase, colour: Rgb<u8>, reason: ExclusionReason) -> usize {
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

fn draw_too_short(canvas: &mut Canvas, db: &GraspDatabase, colour: Rgb<u8>) -> usize {
    draw_excluded(canvas, db, colour, ExclusionReason::TooShort)
}

fn draw_unreachable(canvas: &mut Canvas, db: &GraspDatabase, colour: Rgb<u8>) -> usize {
    draw_excluded(canvas, db, colour, ExclusionReason::Unreachable)
}

fn draw_regions(canvas: &mut Canvas, db: &GraspDatabase, colour: Rgb<u8>) -> usize {
    let width_px = canvas.style.stroke_px(REGION_WEIGHT);
    for region in &db.regions {
        canvas.stroke_haloed(region.item.start, region.item.end, width_px, colour);
    }
    db.regions.len()
}

/// The vertices whose reflex flag is `reflex` (a missing flag counts as convex).
fn vertices_of_kind(db: &GraspDatabase, reflex: bool) -> impl Iterator<Item = Point2> + '_ {
    let flags = &db.contour.reflex;
    db.contour
        .vertices
        .iter()
        .enumerate()
        .filter(move |(i, _)| flags.get(*i).copied().unwrap_or(false) == reflex)
        .map(|(_, v)| *v)
}

fn draw_convex_vertices(canvas: &mut Canvas, db: &GraspDatabase, colour: Rgb<u8>) -> usize {
    let radius_px = canvas.style.dot_radius_px();
    let mut drawn = 0;
    for v in vertices_of_kind(db, false) {
        canvas.disc_haloed(v, radius_px, colour);
        drawn += 1;
    }
    drawn
}

fn draw_reflex_vertices(canvas: &mut Canvas, db: &GraspDatabase, colour: Rgb<u8>) -> usize {
    let half_side_px = canvas.style.square_half_side_px();
    let mut drawn = 0;
    for v in vertices_of_kind(db, true) {
        canvas.square_haloed(v, half_side_px, colour);
        drawn += 1;
    }
    drawn
}

fn draw_centre_of_mass(canvas: &mut Canvas, db: &GraspDatabase, colour: Rgb<u8>) -> usize {
    let Some(object) = &db.object else {
        return 0;
    };
    let (arm_px, width_px) = (canvas.style.cross_arm_px(), canvas.style.cross_width_px());
    canvas.cross_haloed(object.features.centroid, arm_px, width_px, colour);
    1
}

fn draw_segment_ids(canvas: &mut Canvas, db: &GraspDatabase, colour: Rgb<u8>) -> usize {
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
        let rect = best_label_rect(canvas, db, s.id, &s.item, &label, gap_px, 0.0);
        canvas.shade(rect, BLACK, LABEL_BOX_ALPHA);
        label.draw(canvas, rect, colour);
        canvas.labels.push(rect);
    }
    db.segments.len()
}
