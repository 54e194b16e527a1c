//! The grasp layers: the scene's best grasps drawn over the vision layers, the top one prominent
//! and the others lighter, so that a person sees at once where to put the three fingers; and on
//! each object that holds none of them, its own best grasp, drawn like a lower rank but unnumbered
//! (the numbers are ranks in the scene's `best`), so that every object shows a grasp.
//!
//! For each grasp of the scene's `best` (rank r = position + 1) on the object, or its own best,
//! drawn from the last rank up so that the top grasp ends on top:
//! - the friction cone of each contact, the triangle apex/left/right (edges at atan(mu) from the
//!   inward normal): filled translucent and outlined for rank 1, a faint outline for the others;
//! - the line of action of each contact, from the contact to the focus, where the three lines meet
//!   (dashed for rank 1, faint for the others), and the focus as a ringed dot. A focus far outside
//!   the picture (nearly parallel lines) shows as the top grasp's lines leaving the picture
//!   towards it; the other grasps' lines are drawn only when their focus is on the picture;
//! - the independent range of each contact, the part of its region from `start + lo t` to
//!   `start + hi t` (t the region's unit direction) where that finger may sit whatever the other
//!   two do within theirs, as a thick bar; the contact as a dot on it; and the rank beside the
//!   contact on the outer side ("1", or "2-4" for a contact shared by grasps 2, 3 and 4);
//! - for a two-finger grasp, the parallel jaw: at each contact a pad [`JAW_LENGTH_RADII`] finger
//!   radii long behind the contact along the closing line and two finger radii wide across it,
//!   outlined (the top grasp's in white and wider), so that the closing direction and the room
//!   the jaws need are seen.

use super::canvas::{Canvas, PixelRect};
use super::labels::{Label, best_label_rect, region_segment};
use super::palette::{BLACK, GREY, WHITE};
use super::{OWN_BEST, ObjectView};
use crate::geometry::Point2;
use crate::grasps::{Grasp, GraspContact};
use crate::regions::Region;
use image::Rgb;

/// Width of the independent-range bar of the top grasp and of the others, in thinnest lines.
pub const TOP_RANGE_WEIGHT: f64 = 4.0;
pub const OTHER_RANGE_WEIGHT: f64 = 2.0;

/// Opacity of the top grasp's cone fill, and of the other grasps' cone outlines and lines of action.
const CONE_FILL_ALPHA: f64 = 0.35;
const FAINT_ALPHA: f64 = 0.3;
/// Opacity of the dark halo under the lines of action.
const LINE_HALO_ALPHA: f64 = 0.5;
/// Opacity of the box behind a rank number.
const RANK_BOX_ALPHA: f64 = 0.85;
/// Contacts of different grasps closer than this share one rank label, px.
const SAME_CONTACT_PX: f64 = 1.0;

/// The colour of the fingers' marks (ranges, contacts, rank boxes) of the grasp at `rank` (from 1).
pub fn finger_colour(rank: usize) -> Rgb<u8> {
    if rank == 1 { WHITE } else { GREY }
}

/// The best grasps with their rank (from 1), the last rank first: the drawing order.
fn ranked_bottom_up<'a>(view: &'a ObjectView<'_>) -> impl Iterator<Item = (usize, &'a Grasp)> {
    view.ranked.iter().rev().copied()
}

/// The region numbered `id`: normally at index `id`, otherwise searched for.
fn region_with_id<'a>(view: &'a ObjectView<'_>, id: usize) -> Option<&'a Region> {
    let regions = &view.object.regions;
    match regions.get(id) {
        Some(r) if r.id == id => Some(&r.item),
        _ => regions.iter().find(|r| r.id == id).map(|r| &r.item),
    }
}

/// The ends of finger `finger`'s independent range on its region (valid grasps only):
/// start + beta (end - start) / length.
pub fn range_ends(db: &ObjectView<'_>, grasp: &Grasp, finger: usize) -> Option<(Point2, Point2)> {
    let region = region_with_id(db, grasp.contacts.get(finger)?.region)?;
    let [lo, hi] = grasp.independent_range_px(finger)?;
    // A NaN length fails this too.
    if region.length_px.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let along = |beta_px: f64| region.start + (region.end - region.start) * (beta_px / region.length_px);
    Some((along(lo), along(hi)))
}

pub fn draw_cones(canvas: &mut Canvas, db: &ObjectView<'_>, colour: Rgb<u8>) -> usize {
    let line_px = canvas.style.line_width_px;
    let mut drawn = 0;
    let mut outlined: Vec<[Point2; 3]> = Vec::new();
    for (rank, grasp) in ranked_bottom_up(db) {
        for contact in grasp.contacts.iter() {
            let c = contact.cone;
            let corners = [c.apex, c.left, c.right];
            let edges = [(c.apex, c.left), (c.left, c.right), (c.right, c.apex)];
            if rank == 1 {
                canvas.triangle(c.apex, c.left, c.right, colour, CONE_FILL_ALPHA);
                for (a, b) in edges {
                    canvas.stroke(a, b, line_px, colour, 1.0);
                }
            } else if !outlined.contains(&corners) {
                // A contact shared by several grasps has one cone: outline it once, not darker.
                for (a, b) in edges {
                    canvas.stroke(a, b, line_px, colour, FAINT_ALPHA);
                }
                outlined.push(corners);
            }
            drawn += 1;
        }
    }
    drawn
}

pub fn draw_focus(canvas: &mut Canvas, db: &ObjectView<'_>, colour: Rgb<u8>) -> usize {
    let line_px = canvas.style.line_width_px;
    let mut drawn = 0;
    for (rank, grasp) in ranked_bottom_up(db) {
        let Some(focus) = grasp.focus() else {
            continue;
        };
        // Lines towards a focus off the picture would cross it without meeting anything there:
        // only the top grasp's are worth that clutter.
        let focus_shown = focus.x >= 0.0
            && focus.y >= 0.0
            && focus.x <= f64::from(canvas.width())
            && focus.y <= f64::from(canvas.height());
        for contact in grasp.contacts.iter() {
            if rank == 1 {
                let (dash_px, gap_px) = (5.0 * line_px, 3.0 * line_px);
                let halo_px = line_px + canvas.style.halo_px();
                canvas.dashed(
                    contact.point,
                    focus,
                    halo_px,
                    dash_px,
                    gap_px,
                    BLACK,
                    LINE_HALO_ALPHA,
                );
                canvas.dashed(contact.point, focus, line_px, dash_px, gap_px, colour, 1.0);
            } else if focus_shown {
                canvas.stroke_clipped(contact.point, focus, line_px, colour, FAINT_ALPHA);
            }
        }
        let core_px = focus_core_radius_px(canvas, rank == 1);
        focus_marker(canvas, focus, core_px, finger_colour(rank), colour);
        drawn += 1;
    }
    drawn
}

/// How far a drawn jaw pad reaches behind its contact, in finger radii.
pub const JAW_LENGTH_RADII: f64 = 3.0;

/// The finger radius the object was planned with, px: its own in a depth plan's scene part, else
/// the request's.
fn finger_radius_px(view: &ObjectView<'_>) -> f64 {
    view.scene
        .scene
        .as_ref()
        .and_then(|s| s.objects.iter().find(|o| o.id == view.object.id))
        .map_or(view.scene.params.finger_radius_px, |o| o.finger_radius_px)
}

/// The outline of the pad of a jaw touching at `contact` and closing towards `other`: a rectangle
/// two finger radii wide across the closing line and [`JAW_LENGTH_RADII`] long behind the contact
/// (`None` when the contacts coincide).
pub fn jaw_outline(contact: Point2, other: Point2, radius_px: f64) -> Option<[Point2; 4]> {
    let u = (other - contact).normalized()?;
    let across = Point2::new(-u.y, u.x) * radius_px;
    let back = contact - u * (JAW_LENGTH_RADII * radius_px);
    Some([contact + across, back + across, back - across, contact - across])
}

/// The jaws of the two-finger grasps among the ranked ones, the last rank first: rank 1 in
/// `colour` at [`TOP_RANGE_WEIGHT`], the others in [`finger_colour`] at [`OTHER_RANGE_WEIGHT`].
pub fn draw_jaws(canvas: &mut Canvas, view: &ObjectView<'_>, colour: Rgb<u8>) -> usize {
    let style = canvas.style;
    let radius_px = finger_radius_px(view);
    let mut drawn = 0;
    for (rank, grasp) in ranked_bottom_up(view) {
        let [a, b] = grasp.contacts.as_slice() else {
            continue;
        };
        let (pen, weight) = if rank == 1 {
            (colour, TOP_RANGE_WEIGHT)
        } else {
            (finger_colour(rank), OTHER_RANGE_WEIGHT)
        };
        for (contact, other) in [(a.point, b.point), (b.point, a.point)] {
            if let Some(outline) = jaw_outline(contact, other, radius_px) {
                canvas.polygon_haloed(&outline, style.stroke_px(weight) / 2.0, pen);
            }
        }
        drawn += 1;
    }
    drawn
}

/// Radius of the focus marker's core, px; the white ring around it is one line wider.
pub fn focus_core_radius_px(canvas: &Canvas, top: bool) -> f64 {
    let line_px = canvas.style.line_width_px;
    if top { 1.5 + 1.5 * line_px } else { 0.5 + line_px }
}

/// The focus: a dot in `colour` of radius `core_px` in a `ring`-coloured ring one line wide, over
/// a dark halo.
pub fn focus_marker(canvas: &mut Canvas, at: Point2, core_px: f64, ring: Rgb<u8>, colour: Rgb<u8>) {
    let ring_px = core_px + canvas.style.line_width_px;
    canvas.disc_haloed(at, ring_px, ring);
    canvas.disc(at, core_px, colour, 1.0);
}

/// "1", "2,4" or "2-5": the ranks of the grasps sharing a contact, ascending, runs joined.
pub fn rank_text(ranks: &[usize]) -> String {
    let mut sorted = ranks.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < sorted.len() {
        let mut j = i;
        while j + 1 < sorted.len() && sorted[j + 1] == sorted[j] + 1 {
            j += 1;
        }
        parts.push(match j - i {
            0 => sorted[i].to_string(),
            1 => format!("{},{}", sorted[i], sorted[j]),
            _ => format!("{}-{}", sorted[i], sorted[j]),
        });
        i = j + 1;
    }
    parts.join(",")
}

/// One rank label: the contact it names and the ranks of the grasps touching there.
struct RankLabel<'a> {
    contact: &'a GraspContact,
    ranks: Vec<usize>,
}

fn rank_labels<'a>(view: &'a ObjectView<'_>) -> Vec<RankLabel<'a>> {
    let mut labels: Vec<RankLabel> = Vec::new();
    // An object's own best is not numbered: the numbers are the scene's ranks.
    for &(rank, grasp) in view.ranked.iter().filter(|(rank, _)| *rank != OWN_BEST) {
        for contact in grasp.contacts.iter() {
            let shared = labels.iter_mut().find(|l| {
                l.contact.region == contact.region
                    && l.contact.point.distance(contact.point) < SAME_CONTACT_PX
            });
            match shared {
                Some(label) => label.ranks.push(rank),
                None => labels.push(RankLabel {
                    contact,
                    ranks: vec![rank],
                }),
            }
        }
    }
    labels
}

/// The scene's best grasps on the object: the fingers of each (range bars and contact dots), the
/// top one in `colour` and wider, then their rank numbers.
pub fn draw_best_grasps(canvas: &mut Canvas, view: &ObjectView<'_>, colour: Rgb<u8>) -> usize {
    let drawn = draw_fingers(canvas, view, colour, |rank| rank != OWN_BEST);
    draw_rank_numbers(canvas, view);
    drawn
}

/// The object's own best grasp when none of the scene's best is on it: its fingers in `colour`,
/// as thin as a lower rank's, without a number (the numbers are the scene's ranks).
pub fn draw_own_best(canvas: &mut Canvas, view: &ObjectView<'_>, colour: Rgb<u8>) -> usize {
    draw_fingers(canvas, view, colour, |rank| rank == OWN_BEST)
}

/// The range bars and contact dots of the grasps of `view` whose rank passes `shown`, the last
/// rank first; rank 1 in `colour` and [`TOP_RANGE_WEIGHT`] wide, a scene rank below it in
/// [`finger_colour`], an own best in `colour`, both [`OTHER_RANGE_WEIGHT`] wide.
fn draw_fingers(
    canvas: &mut Canvas,
    view: &ObjectView<'_>,
    colour: Rgb<u8>,
    shown: fn(usize) -> bool,
) -> usize {
    let style = canvas.style;
    let mut drawn = 0;
    for (rank, grasp) in ranked_bottom_up(view).filter(|&(rank, _)| shown(rank)) {
        let top = rank == 1;
        let finger = if top || rank == OWN_BEST {
            colour
        } else {
            finger_colour(rank)
        };
        let weight = if top { TOP_RANGE_WEIGHT } else { OTHER_RANGE_WEIGHT };
        for k in 0..grasp.contacts.len() {
            if let Some((lo, hi)) = range_ends(view, grasp, k) {
                canvas.stroke_haloed(lo, hi, style.stroke_px(weight), finger);
            }
        }
        for contact in grasp.contacts.iter() {
            // The contact dot is wider than its bar, dark-ringed, so it reads on the bar.
            let radius_px = style.stroke_px(weight) / 2.0 + style.line_width_px;
            canvas.disc(contact.point, radius_px + style.line_width_px, BLACK, 1.0);
            canvas.disc(contact.point, radius_px, finger, 1.0);
        }
        drawn += 1;
    }
    drawn
}

/// The rank labels, black on a box of the grasp's finger colour, placed like the segment numbers
/// (outside the object, off the labels already drawn) but anchored at the contact.
fn draw_rank_numbers(canvas: &mut Canvas, db: &ObjectView<'_>) {
    let gap_px = canvas.style.stroke_px(TOP_RANGE_WEIGHT) / 2.0 + canvas.style.halo_px();
    let mut labels = rank_labels(db);
    // The top grasp's labels choose their place first.
    labels.sort_by_key(|l| l.ranks.iter().min().copied().unwrap_or(usize::MAX));
    for label in labels {
        let Some(region) = region_with_id(db, label.contact.region) else {
            continue;
        };
        let segment = region_segment(region);
        let slide = if region.length_px > 0.0 {
            label.contact.beta_px / region.length_px - 0.5
        } else {
            0.0
        };
        let text = Label::new(rank_text(&label.ranks), &canvas.style);
        let rect: PixelRect = best_label_rect(canvas, db, region.segment, &segment, &text, gap_px, slide);
        let top = label.ranks.contains(&1);
        canvas.shade(rect, finger_colour(if top { 1 } else { 2 }), RANK_BOX_ALPHA);
        text.draw(canvas, rect, BLACK);
        canvas.labels.push(rect);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranks_sharing_a_contact_are_written_as_runs() {
        assert_eq!(rank_text(&[1]), "1");
        assert_eq!(rank_text(&[4, 2, 3]), "2-4");
        assert_eq!(rank_text(&[2, 3]), "2,3");
        assert_eq!(rank_text(&[1, 3, 4, 5, 5]), "1,3-5");
        assert_eq!(rank_text(&[]), "");
    }
}
