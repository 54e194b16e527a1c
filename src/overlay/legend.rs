//! The legend: a semi-transparent box with notes, one line per layer that drew something (swatch,
//! label, count), and the counts of no single layer, put in the picture corner where it hides the
//! least.
//!
//! "Hides the least" is scored per corner as the pixels the layers changed inside the box, weighted
//! [`INK_WEIGHT`] times, plus the box's overlap with the object's bounding box (the object matters
//! even where nothing is drawn on it), plus, for each contact, range end and focus of the top grasp inside
//! the box, more than any box can hide otherwise (the top grasp is what the picture is for); ties
//! go to the corner farthest from the object, then to the
//! first of top-left, top-right, bottom-left, bottom-right. The box uses the picture's font scale
//! unless it would then exceed half the picture's width or height; a box larger than the picture
//! (tiny images) is clipped.

use super::canvas::{Canvas, PixelRect, text_size_px};
use super::grasp_layers::{focus_core_radius_px, focus_marker, range_ends};
use super::layers::{Layer, Swatch, TALLIES};
use super::palette::{BLACK, WHITE};
use crate::database::GraspDatabase;
use crate::geometry::Point2;
use image::{GrayImage, Rgb};

/// Opacity of the legend's background.
const BOX_ALPHA: f64 = 0.65;
/// Colour of the counts, dimmer than the labels so the entries read first.
const TALLY_COLOUR: Rgb<u8> = Rgb([200, 200, 200]);
/// A drawn pixel hidden by the legend counts as this many pixels of the bare object: the marks are
/// the plan, the object's inside is only context.
const INK_WEIGHT: i64 = 4;
/// Opacity of the light box behind the sample number.
const NUMBER_SWATCH_ALPHA: f64 = 0.3;
/// Warnings listed at most; the rest are summed up as "+n more".
const MAX_WARNINGS: usize = 3;

/// One legend line: an optional swatch, a label, an optional count right-aligned.
struct Row<'a> {
    swatch: Option<&'a Layer>,
    label: String,
    count: Option<usize>,
    colour: Rgb<u8>,
}

/// The legend's rows, in blocks (notes, layers, tallies), and its size at one font scale.
struct Layout<'a> {
    scale: i64,
    blocks: [Vec<Row<'a>>; 3],
    width: i64,
    height: i64,
}

impl Layout<'_> {
    fn pad(&self) -> i64 {
        3 * self.scale
    }
    fn line_pitch(&self) -> i64 {
        10 * self.scale
    }
    fn swatch_width(&self) -> i64 {
        16 * self.scale
    }
    /// Left edge of the labels of layers and tallies, from the box's left edge.
    fn label_x(&self) -> i64 {
        self.pad() + self.swatch_width() + 4 * self.scale
    }
    /// Space between a label and its count, and between blocks.
    fn gap(&self) -> i64 {
        6 * self.scale
    }
}

/// Notes about the plan as a whole: a missing object, and the warnings by code.
fn notes(db: &GraspDatabase) -> Vec<String> {
    let mut notes = Vec::new();
    if db.object.is_none() {
        notes.push("no object".to_string());
    }
    for w in db.warnings.iter().take(MAX_WARNINGS) {
        notes.push(format!("! {}", w.code));
    }
    if db.warnings.len() > MAX_WARNINGS {
        notes.push(format!("! +{} more", db.warnings.len() - MAX_WARNINGS));
    }
    notes
}

fn layout<'a>(scale: u32, db: &GraspDatabase, drawn: &[&'a Layer]) -> Layout<'a> {
    let note_rows = notes(db).into_iter().map(|label| Row {
        swatch: None,
        label,
        count: None,
        colour: WHITE,
    });
    let layer_rows = drawn.iter().map(|layer| Row {
        swatch: Some(*layer),
        label: layer.label.to_string(),
        count: layer.count.map(|count| count(db)),
        colour: WHITE,
    });
    // Without an object every count is zero: the note says it all.
    let tallies = if db.object.is_some() { TALLIES } else { &[] };
    let tally_rows = tallies.iter().map(|t| Row {
        swatch: None,
        label: t.label.to_string(),
        count: Some((t.count)(db)),
        colour: TALLY_COLOUR,
    });
    let mut l = Layout {
        scale: i64::from(scale),
        blocks: [note_rows.collect(), layer_rows.collect(), tally_rows.collect()],
        width: 0,
        height: 0,
    };
    let text_width = |t: &str| text_size_px(t, scale).0;
    let [notes, layers, tallies] = &l.blocks;
    let labelled = || layers.iter().chain(tallies);
    let label_width = labelled().map(|r| text_width(&r.label)).max().unwrap_or(0);
    let count_width = labelled()
        .filter_map(|r| r.count.map(|c| text_width(&c.to_string()) + l.gap()))
        .max()
        .unwrap_or(0);
    let note_width = notes.iter().map(|r| text_width(&r.label)).max().unwrap_or(0);
    let rows: usize = l.blocks.iter().map(Vec::len).sum();
    let gaps = l
        .blocks
        .iter()
        .filter(|b| !b.is_empty())
        .count()
        .saturating_sub(1);
    l.width = (l.label_x() + label_width + count_width).max(l.pad() + note_width) + l.pad();
    // The last row needs only the glyphs' ink height (7 of 8 rows), not a full pitch.
    let ink_height = 7 * l.scale;
    l.height = 2 * l.pad() + l.line_pitch() * (rows as i64 - 1).max(0) + ink_height + l.gap() * gaps as i64;
    l
}

/// The picture's bounding box of the object: its features' box, else that of the contour.
fn object_box(db: &GraspDatabase) -> Option<PixelRect> {
    if let Some(object) = &db.object {
        let [x0, y0, x1, y1] = object.features.bbox.map(i64::from);
        return Some(PixelRect { x0, y0, x1, y1 });
    }
    let finite = db.contour.vertices.iter().filter(|v| v.is_finite());
    let (mut lo, mut hi) = (
        Point2::new(f64::INFINITY, f64::INFINITY),
        Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for v in finite {
        lo = Point2::new(lo.x.min(v.x), lo.y.min(v.y));
        hi = Point2::new(hi.x.max(v.x), hi.y.max(v.y));
    }
    (lo.x <= hi.x).then(|| PixelRect {
        x0: lo.x.floor().max(-1e15) as i64,
        y0: lo.y.floor().max(-1e15) as i64,
        x1: hi.x.ceil().min(1e15) as i64,
        y1: hi.y.ceil().min(1e15) as i64,
    })
}

/// Pixels inside `rect` that differ from the dimmed input, i.e. that some layer drew on.
fn ink_inside(canvas: &Canvas, gray: &GrayImage, rect: &PixelRect) -> i64 {
    let picture = PixelRect::new(0, 0, i64::from(canvas.width()), i64::from(canvas.height()));
    let r = rect.intersection(&picture);
    let mut ink = 0;
    for y in r.y0..r.y1 {
        for x in r.x0..r.x1 {
            let (x, y) = (x as u32, y as u32);
            let base = gray.get_pixel_checked(x, y).map(|g| super::dimmed(g.0[0]));
            if base != Some(canvas.picture()[(x, y)]) {
                ink += 1;
            }
        }
    }
    ink
}

fn contains(rect: &PixelRect, p: Point2) -> bool {
    p.x >= rect.x0 as f64 && p.x <= rect.x1 as f64 && p.y >= rect.y0 as f64 && p.y <= rect.y1 as f64
}

/// The corner position of a `width` x `height` box that hides the least (see the module doc).
fn place(canvas: &Canvas, gray: &GrayImage, db: &GraspDatabase, width: i64, height: i64) -> PixelRect {
    let (w, h) = (canvas.width(), canvas.height());
    let margin = 2 * i64::from(canvas.style.font_scale);
    let (left, top) = (margin, margin);
    let (right, bottom) = (i64::from(w) - width - margin, i64::from(h) - height - margin);
    let object = object_box(db);
    let corners = [(left, top), (right, top), (left, bottom), (right, bottom)];
    let top_grasp_points: Vec<Point2> = db.grasps.best.first().map_or_else(Vec::new, |g| {
        g.contacts
            .iter()
            .enumerate()
            .flat_map(|(finger, c)| {
                let ends = range_ends(db, g, finger).map_or_else(Vec::new, |(lo, hi)| vec![lo, hi]);
                std::iter::once(c.point).chain(ends)
            })
            .chain(g.focus())
            .collect()
    });
    // More than the ink and object terms of any box in the picture can add up to.
    let top_grasp_penalty = (INK_WEIGHT + 1).saturating_mul(i64::from(w) * i64::from(h) + 1);
    let mut best: Option<(i64, f64, PixelRect)> = None;
    for (x0, y0) in corners {
        let rect = PixelRect::new(x0, y0, width, height).shifted_inside(w, h);
        let covered_grasp_points = top_grasp_points.iter().filter(|&&p| contains(&rect, p)).count();
        let hidden = INK_WEIGHT * ink_inside(canvas, gray, &rect)
            + object.map_or(0, |o| rect.intersection(&o).area())
            + top_grasp_penalty.saturating_mul(covered_grasp_points as i64);
        let distance_px = object.map_or(0.0, |o| rect.centre().distance(o.centre()));
        let better = match best {
            None => true,
            Some((best_hidden, best_distance_px, _)) => {
                hidden < best_hidden || (hidden == best_hidden && distance_px > best_distance_px)
            }
        };
        if better {
            best = Some((hidden, distance_px, rect));
        }
    }
    best.map_or(PixelRect::new(0, 0, width, height), |(_, _, rect)| rect)
}

fn draw_swatch(canvas: &mut Canvas, layer: &Layer, x: i64, text_top: i64, scale: i64, swatch_width: i64) {
    // The glyphs' ink spans rows 0..7 of the 8-row cell, so its middle is 3.5 font pixels down.
    let mid = Point2::new(
        (x as f64) + swatch_width as f64 / 2.0,
        text_top as f64 + 3.5 * scale as f64,
    );
    let s = scale as f64;
    let style = canvas.style;
    match layer.swatch {
        Swatch::Stroke { weight } => {
            let width_px = style.stroke_px(weight).min(6.0 * s);
            let half = Point2::new(swatch_width as f64 / 2.0 - 2.0 * s, 0.0);
            canvas.stroke_haloed(mid - half, mid + half, width_px, layer.colour);
        }
        Swatch::Dot => canvas.disc_haloed(mid, style.dot_radius_px().min(3.5 * s), layer.colour),
        Swatch::Square => canvas.square_haloed(mid, style.square_half_side_px().min(3.5 * s), layer.colour),
        Swatch::Cross => {
            let width_px = style.cross_width_px().min(2.0 * s);
            canvas.cross_haloed(mid, style.cross_arm_px().min(3.5 * s), width_px, layer.colour);
        }
        Swatch::Number => {
            // A digit in a box, as the numbers appear on the picture, but lighter than the legend.
            let (text_w, text_h) = text_size_px("7", scale as u32);
            let left = x + (swatch_width - text_w) / 2;
            let label = PixelRect::new(left - scale, text_top - scale, text_w + scale, text_h + scale);
            canvas.shade(label, WHITE, NUMBER_SWATCH_ALPHA);
            canvas.text(left, text_top, "7", scale as u32, layer.colour);
        }
        Swatch::Cone => {
            // Apex on the left, opening to the right, as wide as the text is high.
            let apex = Point2::new(x as f64 + 2.0 * s, mid.y);
            let reach = Point2::new(swatch_width as f64 - 2.0 * s, 0.0);
            let spread = Point2::new(0.0, 3.5 * s);
            let (left, right) = (apex + reach - spread, apex + reach + spread);
            canvas.triangle(apex, left, right, layer.colour, 0.35);
            for (a, b) in [(apex, left), (left, right), (right, apex)] {
                canvas.stroke(a, b, style.line_width_px.min(s), layer.colour, 1.0);
            }
        }
        Swatch::Focus => {
            let core_px = focus_core_radius_px(canvas, true).min(2.5 * s);
            focus_marker(canvas, mid, core_px, WHITE, layer.colour);
        }
    }
}

/// Draws the legend for the layers in `drawn`, on top of everything else.
pub fn draw(canvas: &mut Canvas, gray: &GrayImage, db: &GraspDatabase, drawn: &[&Layer]) {
    let (w, h) = (i64::from(canvas.width()), i64::from(canvas.height()));
    let mut l = layout(canvas.style.font_scale, db, drawn);
    // A legend over half the picture hides more than the larger font helps.
    if (2 * l.width > w || 2 * l.height > h) && canvas.style.font_scale > 1 {
        l = layout(1, db, drawn);
    }
    let rect = place(canvas, gray, db, l.width, l.height);
    canvas.shade(rect, BLACK, BOX_ALPHA);
    let scale = l.scale as u32;
    let mut y = rect.y0 + l.pad();
    for block in l.blocks.iter().filter(|b| !b.is_empty()) {
        for row in block {
            let label_x = match row.swatch {
                Some(layer) => {
                    draw_swatch(canvas, layer, rect.x0 + l.pad(), y, l.scale, l.swatch_width());
                    rect.x0 + l.label_x()
                }
                None if row.count.is_some() => rect.x0 + l.label_x(),
                None => rect.x0 + l.pad(),
            };
            canvas.text(label_x, y, &row.label, scale, row.colour);
            if let Some(count) = row.count {
                let text = count.to_string();
                let x = rect.x1 - l.pad() - text_size_px(&text, scale).0;
                canvas.text(x, y, &text, scale, row.colour);
            }
            y += l.line_pitch();
        }
        y += l.gap();
    }
}
