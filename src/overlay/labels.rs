//! Where a label goes beside a segment of the contour: the spots tried around the segment, the box
//! of the text at each spot on the outer side, and the choice of the spot that covers the fewest
//! labels already drawn. The segment numbers (`layers`) and the grasps' rank numbers
//! (`grasp_layers`) are both placed this way.

use super::ObjectView;
use super::canvas::{Canvas, PixelRect, Style, text_ink};
use crate::geometry::{Point2, Vec2};
use crate::polygon::Segment;
use crate::regions::Region;
use image::Rgb;

/// A short text drawn in a box on the picture (a segment number, a rank), at the picture's text
/// size. The box is the text's ink box widened by one font-scale pixel on the left and right; above
/// and below, the faint anti-aliased rows of the glyphs' edges are margin enough (one font-scale
/// pixel less), which keeps three numbers stacked in a notch as deep as three digits are high.
pub struct Label {
    pub text: String,
    size_px: f32,
    /// The text's ink box, relative to its origin.
    ink: PixelRect,
    margin_x_px: i64,
    margin_y_px: i64,
}

impl Label {
    pub fn new(text: String, style: &Style) -> Self {
        let size_px = style.text_px();
        let ink = text_ink(&text, size_px);
        Self {
            text,
            size_px,
            ink,
            margin_x_px: i64::from(style.font_scale),
            margin_y_px: i64::from(style.font_scale) - 1,
        }
    }

    /// Width and height of the label's box, px.
    pub fn box_size_px(&self) -> (i64, i64) {
        (
            self.ink.width() + 2 * self.margin_x_px,
            self.ink.height() + 2 * self.margin_y_px,
        )
    }

    /// Draws the text inside `rect`, a box of [`Label::box_size_px`], its ink the margins in from
    /// the box's top-left corner.
    pub fn draw(&self, canvas: &mut Canvas, rect: PixelRect, colour: Rgb<u8>) {
        let x = rect.x0 + self.margin_x_px - self.ink.x0;
        let y = rect.y0 + self.margin_y_px - self.ink.y0;
        canvas.text(x, y, &self.text, self.size_px, colour);
    }
}

/// Unit vector pointing out of the object at a segment: minus its inward normal, or the outward
/// normal of its direction when the stored normal is unusable; straight up for a point.
fn outward_normal(s: &Segment) -> Vec2 {
    let from_tangent = (s.end - s.start)
        .normalized()
        .map(|t| -t.inward_normal_of_ccw_tangent());
    match s.inward_normal.normalized() {
        Some(n) if n.is_finite() => -n,
        _ => from_tangent.unwrap_or(Vec2::new(0.0, -1.0)),
    }
}

/// Where a segment's number may go: `slide` (a fraction of the segment's length, 0 = midpoint) along
/// the segment and `push` (extra box sizes) further out than the nearest place.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LabelSpot {
    pub slide: f64,
    pub push: u32,
}

/// The spots tried for a segment's number, best first: near the midpoint, then sliding towards the
/// ends, then further out.
fn label_spots() -> impl Iterator<Item = LabelSpot> {
    const SLIDES: [f64; 7] = [0.0, -0.2, 0.2, -0.35, 0.35, -0.5, 0.5];
    const PUSHES: u32 = 3;
    (0..=PUSHES).flat_map(|push| SLIDES.iter().map(move |&slide| LabelSpot { slide, push }))
}

/// The box of `label` beside segment `s` at `spot`, and the point of the segment it labels.
///
/// Its centre sits at a + o (e + gap), where a is the
/// labelled point, o the outward normal and e = |o.x| w / 2 + |o.y| h / 2 the box's half extent along
/// o, so its nearest side clears the segment by `gap_px` whatever the segment's direction. The box
/// is then moved inside the picture.
pub fn label_box(
    s: &Segment,
    label: &Label,
    gap_px: f64,
    spot: LabelSpot,
    picture: (u32, u32),
) -> (PixelRect, Point2) {
    let (box_w, box_h) = label.box_size_px();
    let (w, h) = (box_w as f64, box_h as f64);
    let o = outward_normal(s);
    let half_extent_px = o.x.abs() * w / 2.0 + o.y.abs() * h / 2.0;
    let distance_px = half_extent_px + gap_px + f64::from(spot.push) * 2.0 * half_extent_px;
    let anchor = (s.start + s.end) / 2.0 + (s.end - s.start) * spot.slide;
    let centre = anchor + o * distance_px;
    let (x0, y0) = (centre.x - w / 2.0, centre.y - h / 2.0);
    let (x0, y0) = if x0.is_finite() && y0.is_finite() {
        // Far-off coordinates saturate; the shift below brings them back.
        (x0.round() as i64, y0.round() as i64)
    } else {
        (0, 0)
    };
    let rect = PixelRect::new(x0, y0, box_w, box_h).shifted_inside(picture.0, picture.1);
    (rect, anchor)
}

/// Whether the open segments p-q and a-b cross (touching at an end does not count).
fn crosses(p: Point2, q: Point2, a: Point2, b: Point2) -> bool {
    let side = |u: Point2, v: Point2, w: Point2| (v - u).cross(w - u);
    side(p, q, a) * side(p, q, b) < 0.0 && side(a, b, p) * side(a, b, q) < 0.0
}

/// A region as the segment it spans, for placing labels beside it.
pub fn region_segment(r: &Region) -> Segment {
    Segment {
        start: r.start,
        end: r.end,
        length_px: r.length_px,
        inward_normal: r.inward_normal,
        fit_rms_px: 0.0,
        first_point: 0,
        point_count: 0,
    }
}

/// Where `label` of `s`, the segment numbered `own_id` of the object of `view`, goes: of the spots
/// around `base_slide` (a fraction of the segment's length from its midpoint), the first that
/// covers nothing, else the least covering one; what it must not cover is the labels already on
/// the canvas and the boxes of the scene's other objects (a number there would seem to be theirs).
/// A spot from which the label would be seen across another segment of the polygon names the
/// wrong side, so it is out.
pub fn best_label_rect(
    canvas: &Canvas,
    view: &ObjectView<'_>,
    own_id: usize,
    s: &Segment,
    label: &Label,
    gap_px: f64,
    base_slide: f64,
) -> PixelRect {
    let db = view.object;
    let picture = (canvas.width(), canvas.height());
    let others: Vec<PixelRect> = view
        .scene
        .objects
        .iter()
        .filter(|o| o.id != db.id)
        .map(|o| bbox_rect(o.features.bbox))
        .collect();
    let at = |spot: LabelSpot| {
        let spot = LabelSpot {
            slide: (base_slide + spot.slide).clamp(-0.5, 0.5),
            push: spot.push,
        };
        label_box(s, label, gap_px, spot, picture)
    };
    let mut best: Option<(i64, PixelRect)> = None;
    for spot in label_spots() {
        let (rect, anchor) = at(spot);
        let centre = rect.centre();
        let seen_across = db
            .segments
            .iter()
            .any(|o| o.id != own_id && crosses(anchor, centre, o.item.start, o.item.end));
        if seen_across {
            continue;
        }
        let covered = covered_area_px(&rect, &canvas.labels) + covered_area_px(&rect, &others);
        if best.is_none_or(|(least, _)| covered < least) {
            best = Some((covered, rect));
        }
        if covered == 0 {
            break;
        }
    }
    best.map_or_else(|| at(LabelSpot { slide: 0.0, push: 0 }).0, |(_, rect)| rect)
}

/// The area of `rect` covered by `boxes`, px (overlaps among them counted twice).
pub fn covered_area_px(rect: &PixelRect, boxes: &[PixelRect]) -> i64 {
    boxes.iter().map(|b| b.intersection(rect).area()).sum()
}

/// An object's box `[x0, y0, x1, y1]` (x1, y1 exclusive) as a pixel rectangle.
pub fn bbox_rect(bbox: [u32; 4]) -> PixelRect {
    let [x0, y0, x1, y1] = bbox.map(i64::from);
    PixelRect::new(x0, y0, x1 - x0, y1 - y0)
}
