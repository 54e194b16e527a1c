//! The legend: a panel beside the picture, never over it, with notes, one line per layer that drew
//! something (swatch, label, count right-aligned), and the counts of no single layer.
//!
//! The panel uses the picture's text size and line widths ([`Style`]), so its lines read like the
//! labels on the picture; it is as wide as its longest line and as high as its lines.

use super::canvas::{Canvas, PixelRect, Style, text_ink, text_size_px};
use super::grasp_layers::{focus_core_radius_px, focus_marker, jaw_outline};
use super::labels::Label;
use super::layers::{Layer, Swatch, TALLIES};
use super::palette::WHITE;
use crate::database::GraspDatabase;
use crate::geometry::Point2;
use image::{Rgb, RgbImage};

/// The panel's background: darker than the darkest grey of the dimmed picture (40), so the
/// picture's edge shows against it.
pub const BACKGROUND: Rgb<u8> = Rgb([20, 20, 20]);
/// Colour of the tallies, dimmer than the labels so the entries read first.
pub const TALLY_COLOUR: Rgb<u8> = Rgb([200, 200, 200]);
/// Opacity of the light box behind the sample number.
const NUMBER_SWATCH_ALPHA: f64 = 0.3;
/// Warning codes listed at most; the rest are summed up as "+n more".
const MAX_WARNINGS: usize = 3;

/// One legend line: an optional swatch, a label, an optional count right-aligned.
struct Row<'a> {
    swatch: Option<&'a Layer>,
    label: String,
    count: Option<usize>,
    colour: Rgb<u8>,
}

/// The legend's rows, in blocks (notes, layers, tallies), and the panel's size.
struct Layout<'a> {
    style: Style,
    blocks: [Vec<Row<'a>>; 3],
    width: i64,
    height: i64,
}

impl Layout<'_> {
    fn scale(&self) -> i64 {
        i64::from(self.style.font_scale)
    }
    fn pad(&self) -> i64 {
        6 * self.scale()
    }
    /// From one line's top to the next one's: the line height and a fifth of it between lines.
    fn line_pitch(&self) -> i64 {
        (1.2 * self.style.text_px()).ceil() as i64
    }
    fn swatch_width(&self) -> i64 {
        18 * self.scale()
    }
    /// Left edge of the labels of layers and tallies, from the panel's left edge.
    fn label_x(&self) -> i64 {
        self.pad() + self.swatch_width() + 5 * self.scale()
    }
    /// Space between a label and its count, and between blocks.
    fn gap(&self) -> i64 {
        8 * self.scale()
    }
}

/// Notes about the plan as a whole: a missing object, and the warnings by code, in the order they
/// first occur, each once with how often it occurs ("! no_grasping_regions x3": in a scene the
/// same warning often comes from several objects).
fn notes(db: &GraspDatabase) -> Vec<String> {
    let mut notes = Vec::new();
    if db.objects.is_empty() {
        notes.push("no object".to_string());
    }
    let mut codes: Vec<(&str, usize)> = Vec::new();
    for w in &db.warnings {
        match codes.iter_mut().find(|(code, _)| *code == w.code) {
            Some((_, n)) => *n += 1,
            None => codes.push((w.code, 1)),
        }
    }
    for &(code, n) in codes.iter().take(MAX_WARNINGS) {
        notes.push(if n > 1 {
            format!("! {code} x{n}")
        } else {
            format!("! {code}")
        });
    }
    if codes.len() > MAX_WARNINGS {
        notes.push(format!("! +{} more", codes.len() - MAX_WARNINGS));
    }
    notes
}

fn layout<'a>(style: Style, db: &GraspDatabase, drawn: &[&'a Layer]) -> Layout<'a> {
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
    // Without an object the sums are zero and the note says it all; what was found and not
    // planned (an `at` off every object, objects at the border) still explains the picture.
    let tally_rows = TALLIES
        .iter()
        .filter(|t| (t.shown)(db) && (!db.objects.is_empty() || (t.count)(db) > 0))
        .map(|t| Row {
            swatch: None,
            label: t.label.to_string(),
            count: Some((t.count)(db)),
            colour: TALLY_COLOUR,
        });
    let mut l = Layout {
        style,
        blocks: [note_rows.collect(), layer_rows.collect(), tally_rows.collect()],
        width: 0,
        height: 0,
    };
    let size_px = style.text_px();
    let text_width = |t: &str| text_size_px(t, size_px).0;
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
    // The last line needs only its own height, not a full pitch.
    let line_height = text_size_px("", size_px).1;
    l.height = 2 * l.pad() + l.line_pitch() * (rows as i64 - 1).max(0) + line_height + l.gap() * gaps as i64;
    l
}

/// Draws the swatch of `layer` in the `swatch_width` x (text height) cell at `x`, centred on the
/// height `mid_y` (the middle of the labels' lower-case letters).
fn draw_swatch(canvas: &mut Canvas, layer: &Layer, x: i64, mid_y: f64, swatch_width: i64) {
    let mid = Point2::new(x as f64 + swatch_width as f64 / 2.0, mid_y);
    let style = canvas.style;
    let s = f64::from(style.font_scale);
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
            canvas.cross_haloed(mid, style.cross_arm_px().min(4.5 * s), width_px, layer.colour);
        }
        Swatch::Number => {
            // A digit in a box, as the numbers appear on the picture, but lighter than the legend.
            let label = Label::new("7".to_string(), &style);
            let (w, h) = label.box_size_px();
            let left = (mid.x - w as f64 / 2.0).round() as i64;
            let top = (mid.y - h as f64 / 2.0).round() as i64;
            let rect = PixelRect::new(left, top, w, h);
            canvas.shade(rect, WHITE, NUMBER_SWATCH_ALPHA);
            label.draw(canvas, rect, layer.colour);
        }
        Swatch::Cone => {
            // Apex on the left, opening to the right, about as wide as a capital is high.
            let apex = Point2::new(x as f64 + 2.0 * s, mid.y);
            let reach = Point2::new(swatch_width as f64 - 4.0 * s, 0.0);
            let spread = Point2::new(0.0, 4.5 * s);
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
        Swatch::Jaw => {
            // Two small pads facing each other across the middle of the cell.
            let gap = Point2::new(2.0 * s, 0.0);
            let radius_px = 2.0 * s;
            for (contact, other) in [(mid - gap, mid + gap), (mid + gap, mid - gap)] {
                if let Some(outline) = jaw_outline(contact, other, radius_px) {
                    canvas.polygon_haloed(&outline, style.line_width_px.min(s), layer.colour);
                }
            }
        }
    }
}

/// The legend of the layers in `drawn` as a panel of its own, drawn with the picture's `style`.
pub fn panel(style: Style, db: &GraspDatabase, drawn: &[&Layer]) -> RgbImage {
    let l = layout(style, db, drawn);
    let (w, h) = (
        l.width.clamp(0, i64::from(u32::MAX)),
        l.height.clamp(0, i64::from(u32::MAX)),
    );
    let mut canvas = Canvas::with_style(RgbImage::from_pixel(w as u32, h as u32, BACKGROUND), style);
    let size_px = style.text_px();
    let x_height = text_ink("x", size_px);
    let mid_offset_px = (x_height.y0 + x_height.y1) as f64 / 2.0;
    let mut y = l.pad();
    for block in l.blocks.iter().filter(|b| !b.is_empty()) {
        for row in block {
            let label_x = match row.swatch {
                Some(layer) => {
                    draw_swatch(
                        &mut canvas,
                        layer,
                        l.pad(),
                        y as f64 + mid_offset_px,
                        l.swatch_width(),
                    );
                    l.label_x()
                }
                None if row.count.is_some() => l.label_x(),
                None => l.pad(),
            };
            canvas.text(label_x, y, &row.label, size_px, row.colour);
            if let Some(count) = row.count {
                let text = count.to_string();
                let x = l.width - l.pad() - text_size_px(&text, size_px).0;
                canvas.text(x, y, &text, size_px, row.colour);
            }
            y += l.line_pitch();
        }
        y += l.gap();
    }
    canvas.into_picture()
}
