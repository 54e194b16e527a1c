//! The overlay's tests: layers, legend and labels on hand-made plans and on plans of the real pipeline.

use super::canvas::{Style, TEXT_PX, text_ink, text_size_px};
use super::labels::{Label, LabelSpot, label_box};
use super::layers::LAYERS;
use super::palette;
use super::*;
use crate::contour::ObjectFeatures;
use crate::database::{ContourInfo, Counts, ImageInfo, SceneCounts, SceneObject, Timings, Warning, numbered};
use crate::geometry::{Point2, Vec2, signed_area_displayed};
use crate::params::PlanParams;
use crate::polygon::Segment;
use crate::regions::{ExcludedSegment, ExclusionReason, Region};
use proptest::prelude::*;

const FINGER_RADIUS_PX: f64 = 6.0;

fn p(x: f64, y: f64) -> Point2 {
    Point2::new(x, y)
}

/// A dark 120 x 90 block at (40, 30) on a light 320 x 240 background (the smallest common camera
/// size), with a 10 px wide, 30 px deep notch cut into its top edge at x in [100, 110].
fn notched_block_image() -> GrayImage {
    GrayImage::from_fn(320, 240, |x, y| {
        let in_block = (40..160).contains(&x) && (30..120).contains(&y);
        let in_notch = (100..110).contains(&x) && (30..60).contains(&y);
        // A gentle gradient so the dimmed background is not flat.
        let light = 200 + (x / 20) as u8;
        image::Luma([if in_block && !in_notch { 50 } else { light }])
    })
}

/// Object `id` as a plan of the polygon `vertices` (counter-clockwise as displayed) would give it
/// with fr = 6: a segment shorter than 2 fr is too short, those listed in `unreachable` are
/// unreachable, every other one carries one region that keeps fr off both corners. Reflex flags,
/// centroid and box come from the polygon itself; it has no grasps.
fn object_of_polygon(id: usize, vertices: Vec<Point2>, unreachable: &[usize]) -> SceneObject {
    let n = vertices.len();
    let segments: Vec<Segment> = (0..n)
        .map(|i| {
            let (start, end) = (vertices[i], vertices[(i + 1) % n]);
            let t = (end - start) / start.distance(end);
            Segment {
                start,
                end,
                length_px: start.distance(end),
                inward_normal: t.inward_normal_of_ccw_tangent(),
                fit_rms_px: 0.0,
                first_point: 0,
                point_count: 0,
            }
        })
        .collect();
    // Counter-clockwise as displayed, a convex corner turns left on screen: raw cross < 0.
    let reflex: Vec<bool> = (0..n)
        .map(|i| {
            let (prev, here, next) = (vertices[(i + n - 1) % n], vertices[i], vertices[(i + 1) % n]);
            (here - prev).cross(next - here) > 0.0
        })
        .collect();
    let mut excluded = Vec::new();
    let mut regions = Vec::new();
    for (i, s) in segments.iter().enumerate() {
        let reason = if s.length_px < 2.0 * FINGER_RADIUS_PX {
            Some(ExclusionReason::TooShort)
        } else if unreachable.contains(&i) {
            Some(ExclusionReason::Unreachable)
        } else {
            None
        };
        if let Some(reason) = reason {
            excluded.push(ExcludedSegment { segment: i, reason });
            continue;
        }
        let t = (s.end - s.start) / s.length_px;
        regions.push(Region {
            segment: i,
            start: s.start + t * FINGER_RADIUS_PX,
            end: s.end - t * FINGER_RADIUS_PX,
            length_px: s.length_px - 2.0 * FINGER_RADIUS_PX,
            inward_normal: s.inward_normal,
            offset_px: FINGER_RADIUS_PX,
        });
    }
    let area_px = signed_area_displayed(&vertices);
    // Polygon centroid: sum over edges of (a + b) (a x b), over 6 A; the raw cross product has
    // the opposite sign of the displayed area.
    let weighted = (0..n).fold(Vec2::new(0.0, 0.0), |acc, i| {
        let (a, b) = (vertices[i], vertices[(i + 1) % n]);
        acc + (a + b) * a.cross(b)
    });
    let centroid = weighted / (-6.0 * area_px);
    let (x0, y0) = vertices
        .iter()
        .fold((f64::MAX, f64::MAX), |(x, y), v| (x.min(v.x), y.min(v.y)));
    let (x1, y1) = vertices
        .iter()
        .fold((f64::MIN, f64::MIN), |(x, y), v| (x.max(v.x), y.max(v.y)));
    let torque_scale_px = vertices.iter().map(|v| v.distance(centroid)).fold(0.0, f64::max);
    let counts = Counts {
        segments: segments.len(),
        regions: regions.len(),
        excluded_segments: excluded.len(),
        ..Counts::default()
    };
    SceneObject {
        id,
        label: None,
        features: ObjectFeatures {
            area_px,
            centroid,
            orientation_rad: 0.0,
            major_axis_px: x1 - x0,
            minor_axis_px: y1 - y0,
            bbox: [x0 as u32, y0 as u32, x1 as u32, y1 as u32],
        },
        torque_scale_px,
        contour: ContourInfo { vertices, reflex },
        segments: numbered(segments),
        regions: numbered(regions),
        excluded_segments: excluded,
        grasps: Default::default(),
        counts,
    }
}

/// The database of a scene of `objects` on a `width` x `height` picture: its best grasps and
/// counts as the pipeline would derive them from the objects'.
fn scene_of(objects: Vec<SceneObject>, width: u32, height: u32) -> GraspDatabase {
    let params = PlanParams::default();
    let best = crate::database::scene_best(&objects, params.best);
    let counts = SceneCounts {
        objects_found: objects.len(),
        objects_planned: objects.len(),
        border_dropped: 0,
        triplets: objects.iter().map(|o| o.counts.triplets).sum(),
        pairs: objects.iter().map(|o| o.counts.pairs).sum(),
        valid: objects.iter().map(|o| o.counts.valid).sum(),
        rejected: objects.iter().map(|o| o.counts.rejected).sum(),
    };
    GraspDatabase {
        api_version: crate::database::API_VERSION,
        request_id: None,
        image: ImageInfo { width, height },
        params,
        objects,
        best,
        counts,
        timings_ms: Timings::default(),
        warnings: Vec::new(),
        scene: None,
    }
}

/// The database of a scene holding the one object [`object_of_polygon`] makes of `vertices`.
fn plan_of_polygon(vertices: Vec<Point2>, width: u32, height: u32, unreachable: &[usize]) -> GraspDatabase {
    scene_of(vec![object_of_polygon(0, vertices, unreachable)], width, height)
}

/// The one object of a single-object test plan.
fn only(db: &GraspDatabase) -> &SceneObject {
    assert_eq!(db.objects.len(), 1, "a single-object plan");
    &db.objects[0]
}

/// The plan of [`notched_block_image`]: the notch's bottom is too short (10 < 2 fr), its sides
/// unreachable (a 12 px fingertip does not fit a 10 px notch), its bottom corners reflex.
fn notched_block_database() -> GraspDatabase {
    let vertices = vec![
        p(40.0, 30.0),
        p(40.0, 120.0),
        p(160.0, 120.0),
        p(160.0, 30.0),
        p(110.0, 30.0),
        p(110.0, 60.0),
        p(100.0, 60.0),
        p(100.0, 30.0),
    ];
    plan_of_polygon(vertices, 320, 240, &[4, 6])
}

/// A ten-pointed star (20 slanted segments, 10 reflex corners) on a 640 x 480 picture, with two
/// segments marked unreachable.
fn star_database() -> GraspDatabase {
    star_database_zoomed(1.0)
}

/// [`star_database`] with every length multiplied by `zoom`.
fn star_database_zoomed(zoom: f64) -> GraspDatabase {
    let vertices: Vec<Point2> = (0..20)
        .map(|k| {
            // Decreasing angle with y down runs counter-clockwise as displayed.
            let angle = 0.3 - f64::from(k) * std::f64::consts::PI / 10.0;
            let radius_px = if k % 2 == 0 { 170.0 } else { 80.0 };
            p(260.0 + radius_px * angle.cos(), 250.0 + radius_px * angle.sin()) * zoom
        })
        .collect();
    let (w, h) = ((640.0 * zoom) as u32, (480.0 * zoom) as u32);
    plan_of_polygon(vertices, w, h, &[3, 4])
}

fn star_image() -> GrayImage {
    star_image_for(&star_database())
}

/// A light object on a dark, slightly graded background.
fn star_image_for(db: &GraspDatabase) -> GrayImage {
    GrayImage::from_fn(db.image.width, db.image.height, |x, y| {
        let centre = p(f64::from(x) + 0.5, f64::from(y) + 0.5);
        let inside = crate::geometry::point_in_polygon(centre, &only(db).contour.vertices);
        let shade = 40 + (y * 30 / db.image.height.max(1)) as u8;
        image::Luma([if inside { 190 } else { shade }])
    })
}

/// A 200 x 160 white rectangle at (140, 100) on a black 480 x 360 picture, room enough for the
/// legend beside it.
fn rectangle_image() -> GrayImage {
    GrayImage::from_fn(480, 360, |x, y| {
        let inside = (140..340).contains(&x) && (100..260).contains(&y);
        image::Luma([if inside { 255 } else { 0 }])
    })
}

fn empty_database(width: u32, height: u32) -> GraspDatabase {
    GraspDatabase::empty(
        ImageInfo { width, height },
        PlanParams::default(),
        vec![Warning::new("no_object_found", "nothing in the picture")],
    )
}

/// The pixels of `text` drawn at `size_px`, relative to its origin, with their coverage in [0, 1]:
/// those of its ink box that it covers by at least half, and those it leaves alone.
fn text_template(text: &str, size_px: f32) -> Vec<(i64, i64, f64)> {
    let ink = text_ink(text, size_px);
    let (w, h) = (ink.width() as u32, ink.height() as u32);
    let mut scratch = RgbImage::new(w, h);
    super::text::draw(&mut scratch, -ink.x0, -ink.y0, text, size_px, palette::WHITE);
    scratch
        .enumerate_pixels()
        .filter(|(_, _, px)| px.0[0] == 0 || px.0[0] >= 128)
        .map(|(x, y, px)| {
            let coverage = f64::from(px.0[0]) / 255.0;
            (i64::from(x) + ink.x0, i64::from(y) + ink.y0, coverage)
        })
        .collect()
}

/// Origins where `text` is drawn at `size_px` in `colour`: every pixel the text covers by a
/// fraction c >= 1/2 within (1 - c) 255 + 1 of `colour` in each channel, as blending with any
/// background leaves it, and every pixel of its ink box that it leaves alone at least 64 away
/// from `colour` in some channel.
fn find_text(picture: &RgbImage, text: &str, size_px: f32, colour: Rgb<u8>) -> Vec<(i64, i64)> {
    let template = text_template(text, size_px);
    let ink = text_ink(text, size_px);
    let (w, h) = (i64::from(picture.width()), i64::from(picture.height()));
    let mut found = Vec::new();
    if template.iter().all(|&(_, _, c)| c == 0.0) {
        return found;
    }
    let distance = |p: Rgb<u8>| {
        p.0.iter()
            .zip(colour.0)
            .map(|(&a, b)| (f64::from(a) - f64::from(b)).abs())
            .fold(0.0, f64::max)
    };
    for y in -ink.y0..=h - ink.y1 {
        for x in -ink.x0..=w - ink.x1 {
            let matches = template.iter().all(|&(dx, dy, c)| {
                let d = distance(picture[((x + dx) as u32, (y + dy) as u32)]);
                if c == 0.0 {
                    d >= 64.0
                } else {
                    d <= (1.0 - c) * 255.0 + 1.0
                }
            });
            if matches {
                found.push((x, y));
            }
        }
    }
    found
}

fn fixtures() -> [(GrayImage, GraspDatabase); 2] {
    [
        (notched_block_image(), notched_block_database()),
        (star_image(), star_database()),
    ]
}

#[test]
fn the_test_plans_are_counter_clockwise_with_the_expected_corners() {
    let block_db = notched_block_database();
    let block = only(&block_db);
    assert_eq!(signed_area_displayed(&block.contour.vertices), 10500.0);
    assert_eq!(
        block.contour.reflex,
        [false, false, false, false, false, true, true, false]
    );
    let c = block.features.centroid;
    // Block minus notch: ((100, 75) 10800 - (105, 45) 300) / 10500.
    let expected = p(1048500.0 / 10500.0, 796500.0 / 10500.0);
    assert!(c.distance(expected) < 1e-9, "centroid {c:?}, tolerance 1e-9 px");
    let star_db = star_database();
    let star = only(&star_db);
    assert!(signed_area_displayed(&star.contour.vertices) > 0.0);
    assert_eq!(star.contour.reflex.iter().filter(|&&r| r).count(), 10);
}

#[test]
fn the_overlay_is_the_image_with_the_legend_panel_to_its_right() {
    for (gray, db) in fixtures() {
        let (plan, style, drawn) = plan_picture(&gray, &db);
        let panel = legend::panel(style, &db, &drawn);
        let picture = render(&gray, &db);
        let (w, h) = gray.dimensions();
        assert_eq!(picture.dimensions(), (w + panel.width(), h.max(panel.height())));
        // The legend hides nothing: the image part is the plan as drawn, pixel for pixel.
        let image_part = image::imageops::crop_imm(&picture, 0, 0, w, h).to_image();
        assert!(image_part == plan, "the image part is the plan alone");
        let panel_part = image::imageops::crop_imm(&picture, w, 0, panel.width(), panel.height()).to_image();
        assert!(panel_part == panel, "the panel is the legend");
    }
}

#[test]
fn every_grasping_region_shows_its_colour_at_its_midpoint() {
    for (gray, db) in fixtures() {
        let picture = render(&gray, &db);
        for region in &only(&db).regions {
            // The pixel holding the midpoint has its centre within 0.71 px of the skeleton, well
            // inside the 3 px stroke's fully covered core (1 px from the skeleton).
            let m = (region.item.start + region.item.end) / 2.0;
            let pixel = picture[(m.x.floor() as u32, m.y.floor() as u32)];
            assert_eq!(pixel, palette::BLUISH_GREEN, "region {} at {m:?}", region.id);
        }
    }
}

#[test]
fn excluded_segments_show_the_colour_of_their_reason() {
    let db = notched_block_database();
    let picture = render(&notched_block_image(), &db);
    // Segment 5, the notch bottom (100..110, 60), is too short; segment 4 (x = 110) unreachable.
    assert_eq!(picture[(105, 60)], palette::YELLOW);
    assert_eq!(picture[(110, 45)], palette::REDDISH_PURPLE);
    assert_ne!(picture[(105, 60)], picture[(110, 45)]);
}

#[test]
fn each_segment_number_is_drawn_near_its_segment_on_the_outer_side() {
    for (gray, db) in fixtures() {
        let picture = render(&gray, &db);
        let style = Style::for_picture(gray.width(), gray.height());
        for s in &only(&db).segments {
            let text = s.id.to_string();
            let label = Label::new(text.clone(), &style);
            let (box_w, box_h) = label.box_size_px();
            let ink = text_ink(&text, TEXT_PX);
            let found = find_text(&picture, &text, TEXT_PX, palette::WHITE);
            // Near: within the 3.5 px gap plus the box's half diagonal, with 1 px of slack.
            let near_px = 3.5 + f64::hypot(box_w as f64, box_h as f64) / 2.0 + 1.0;
            let m = (s.item.start + s.item.end) / 2.0;
            let placed_well = found.iter().any(|&(x, y)| {
                let centre = p(x as f64, y as f64) + ink.centre();
                let near = crate::geometry::distance_to_segment(centre, s.item.start, s.item.end) <= near_px;
                (centre - m).dot(s.item.inward_normal) < 0.0 && near
            });
            let spot = LabelSpot { slide: 0.0, push: 0 };
            let ideal = label_box(&s.item, &label, 3.5, spot, gray.dimensions()).0;
            assert!(
                placed_well,
                "segment {} number at {found:?}, ideally at {ideal:?}",
                s.id
            );
        }
    }
}

#[test]
fn the_centre_of_mass_cross_is_drawn_in_orange() {
    let db = notched_block_database();
    let picture = render(&notched_block_image(), &db);
    let c = only(&db).features.centroid;
    assert_eq!(picture[(c.x as u32, c.y as u32)], palette::ORANGE);
}

/// The top-left corner of the one place where `label` is written, and whether `count` is written
/// on the same line to its right, in `colour`.
fn legend_row(picture: &RgbImage, label: &str, count: Option<usize>, colour: Rgb<u8>) -> Option<bool> {
    let found = find_text(picture, label, TEXT_PX, colour);
    let &[(x, y)] = found.as_slice() else {
        return None;
    };
    let label_end = x + text_size_px(label, TEXT_PX).0;
    Some(count.is_none_or(|c| {
        find_text(picture, &c.to_string(), TEXT_PX, colour)
            .iter()
            .any(|&(cx, cy)| cy == y && cx > label_end)
    }))
}

#[test]
fn the_legend_lists_the_layers_that_drew_with_their_counts() {
    let db = notched_block_database();
    let picture = render(&notched_block_image(), &db);
    // Each layer, and the count its legend row shows (None: the layer draws nothing here, so it
    // has no row: the block lies inside the picture and this plan has no grasps).
    let expected = [
        ("contour", Some(None)),
        ("objects", Some(Some(1))),
        ("regions", Some(Some(5))),
        ("too short", Some(Some(1))),
        ("unreachable", Some(Some(2))),
        ("picture edge", None),
        ("convex", Some(Some(6))),
        ("reflex", Some(Some(2))),
        ("centroid", Some(None)),
        ("segments", Some(Some(8))),
        ("cones", None),
        ("focus", None),
        ("jaws", None),
        ("own best", None),
        ("best grasps", None),
    ];
    assert_eq!(LAYERS.len(), expected.len());
    for (layer, (label, row)) in LAYERS.iter().zip(expected) {
        assert_eq!(layer.label, label);
        let shown = legend_row(&picture, label, row.flatten(), palette::WHITE);
        assert_eq!(shown, row.map(|_| true), "{label}");
    }
    let tally_colour = Rgb([200, 200, 200]);
    assert_eq!(
        legend_row(&picture, "excluded", Some(3), tally_colour),
        Some(true)
    );
}

/// The plan of [`rectangle_image`] by the real pipeline, with its grasps: by Otsu, since the
/// `surface` default finds no object on a noiseless two-tone picture (main after 4419a4c).
fn rectangle_plan() -> GraspDatabase {
    let params = PlanParams {
        segmentation: crate::params::Segmentation::Otsu,
        ..PlanParams::default()
    };
    let db = crate::pipeline::plan_gray(&rectangle_image(), None, &params);
    assert!(db.is_ok(), "the rectangle plans");
    db.unwrap_or_else(|_| empty_database(480, 360))
}

#[test]
fn the_top_grasp_shows_its_cones_ranges_and_focus() {
    let (gray, db) = (rectangle_image(), rectangle_plan());
    let picture = render(&gray, &db);
    let top = db.best.first().map(|b| &b.grasp);
    let view = ObjectView::of(&db, only(&db));
    assert!(
        top.is_some_and(|g| g.contacts.len() == 3),
        "the rectangle has a best grasp"
    );
    let Some(top) = top else { return };
    let at = |q: Point2| picture[(q.x.floor() as u32, q.y.floor() as u32)];
    for (finger, c) in top.contacts.iter().enumerate() {
        // The fill mixes 35 % blue into the dimmed grey: blue exceeds red by 0.35 (178 - 0),
        // about 62, minus rounding; a faint outline or line on top keeps it bluish.
        let centroid = (c.cone.apex + c.cone.left + c.cone.right) / 3.0;
        let Rgb([r, _, b]) = at(centroid);
        assert!(
            i32::from(b) - i32::from(r) >= 40,
            "cone at {centroid:?}: {:?}",
            at(centroid)
        );
        let ends = grasp_layers::range_ends(&view, top, finger);
        assert!(ends.is_some(), "contact on region {} has a range", c.region);
        let Some((lo, hi)) = ends else { continue };
        // Along the bar, away from the contact's dot (radius 4 px with its ring here): the
        // pixel holding the skeleton lies in the 4 px bar's fully covered core (1.5 px).
        let mut checked = 0;
        for k in 1..20 {
            let q = lo + (hi - lo) * (f64::from(k) / 20.0);
            if q.distance(c.point) > 5.0 {
                assert_eq!(at(q), palette::WHITE, "range of region {} at {q:?}", c.region);
                checked += 1;
            }
        }
        assert!(checked > 0, "range of region {} is longer than the dot", c.region);
    }
    let focus = top.focus().unwrap_or_default();
    assert!(
        focus.x > 0.0 && focus.y > 0.0 && focus.x < 320.0 && focus.y < 240.0,
        "{focus:?}"
    );
    assert_eq!(at(focus), palette::BLUE, "focus at {focus:?}");
    assert_eq!(
        find_text(&picture, "1", TEXT_PX, palette::BLACK).len(),
        3,
        "one '1' per contact"
    );
}

#[test]
fn the_legend_lists_the_grasp_layers_and_the_triplet_counts() {
    let (gray, db) = (rectangle_image(), rectangle_plan());
    let picture = render(&gray, &db);
    for (label, count) in [
        ("cones", None),
        ("focus", None),
        ("best grasps", Some(db.best.len())),
    ] {
        assert_eq!(
            legend_row(&picture, label, count, palette::WHITE),
            Some(true),
            "{label}"
        );
    }
    let tally_colour = Rgb([200, 200, 200]);
    assert!(db.counts.triplets > 0 && db.counts.valid > 0);
    for (label, count) in [
        ("triplets", db.counts.triplets),
        ("valid", db.counts.valid),
        ("rejected", db.counts.rejected),
    ] {
        assert_eq!(
            legend_row(&picture, label, Some(count), tally_colour),
            Some(true),
            "{label}"
        );
    }
}

#[test]
fn a_plan_without_valid_grasps_renders_without_grasp_marks() {
    let mut db = rectangle_plan();
    let focus = db.best.first().and_then(|b| b.grasp.focus()).unwrap_or_default();
    db.best.clear();
    for o in &mut db.objects {
        o.grasps.best.clear();
        o.grasps.valid.clear();
    }
    let gray = rectangle_image();
    let picture = render(&gray, &db);
    assert!(find_text(&picture, "best grasps", TEXT_PX, palette::WHITE).is_empty());
    assert!(find_text(&picture, "cones", TEXT_PX, palette::WHITE).is_empty());
    assert_ne!(picture[(focus.x as u32, focus.y as u32)], palette::BLUE);
    let tally_colour = Rgb([200, 200, 200]);
    let triplets = db.counts.triplets;
    assert_eq!(
        legend_row(&picture, "triplets", Some(triplets), tally_colour),
        Some(true)
    );
}

#[test]
fn the_legend_is_beside_the_image_even_when_the_object_fills_it() {
    // The block's plan on a crop that holds little more than the block: no corner is free.
    let db = notched_block_database();
    let gray = image::imageops::crop_imm(&notched_block_image(), 30, 20, 140, 110).to_image();
    let db = shifted_database(&db, -30.0, -20.0, gray.dimensions());
    let picture = render(&gray, &db);
    for label in ["contour", "regions", "segments", "excluded"] {
        let found = find_text(&picture, label, TEXT_PX, palette::WHITE)
            .into_iter()
            .chain(find_text(&picture, label, TEXT_PX, legend::TALLY_COLOUR))
            .collect::<Vec<_>>();
        assert_eq!(found.len(), 1, "{label}: {found:?}");
        assert!(found.iter().all(|&(x, _)| x >= 140), "{label} at {found:?}");
    }
    let (plan, _, _) = plan_picture(&gray, &db);
    let image_part = image::imageops::crop_imm(&picture, 0, 0, 140, 110).to_image();
    assert!(image_part == plan, "the image part is the plan alone");
}

/// `db` moved by (dx, dy) px onto a `size` picture.
fn shifted_database(db: &GraspDatabase, dx: f64, dy: f64, size: (u32, u32)) -> GraspDatabase {
    let d = Vec2::new(dx, dy);
    let mut db = db.clone();
    db.image = ImageInfo {
        width: size.0,
        height: size.1,
    };
    for object in &mut db.objects {
        for v in &mut object.contour.vertices {
            *v = *v + d;
        }
        for s in &mut object.segments {
            s.item.start = s.item.start + d;
            s.item.end = s.item.end + d;
        }
        for r in &mut object.regions {
            r.item.start = r.item.start + d;
            r.item.end = r.item.end + d;
        }
        object.features.centroid = object.features.centroid + d;
        let [x0, y0, x1, y1] = object.features.bbox;
        object.features.bbox = [
            (f64::from(x0) + dx) as u32,
            (f64::from(y0) + dy) as u32,
            (f64::from(x1) + dx) as u32,
            (f64::from(y1) + dy) as u32,
        ];
    }
    db
}

#[test]
fn a_layer_that_draws_nothing_stays_out_of_the_legend() {
    let mut db = notched_block_database();
    for o in &mut db.objects {
        o.contour.reflex = vec![false; o.contour.vertices.len()];
    }
    let picture = render(&notched_block_image(), &db);
    assert!(find_text(&picture, "reflex", TEXT_PX, palette::WHITE).is_empty());
    assert_eq!(
        legend_row(&picture, "convex", Some(8), palette::WHITE),
        Some(true)
    );
}

#[test]
fn an_empty_database_renders_the_dimmed_image_with_a_no_object_note() {
    let gray = notched_block_image();
    let picture = render(&gray, &empty_database(320, 240));
    assert_eq!(find_text(&picture, "no object", TEXT_PX, palette::WHITE).len(), 1);
    // Far from the legend, the picture is just the dimmed input.
    assert_eq!(picture[(150, 100)], dimmed(gray[(150, 100)].0[0]));
}

#[test]
fn tiny_pictures_render_without_panicking() {
    for (w, h) in [(1, 1), (8, 8), (1, 40), (40, 1)] {
        let gray = GrayImage::from_pixel(w, h, image::Luma([128]));
        let picture = render(&gray, &empty_database(w, h));
        assert!(picture.width() > w && picture.height() >= h);
        assert_eq!(picture[(0, 0)], dimmed(128));
        assert_eq!(find_text(&picture, "no object", TEXT_PX, palette::WHITE).len(), 1);
        // A database larger than the picture is clipped, not an error.
        let picture = render(&gray, &notched_block_database());
        assert!(picture.width() > w && picture.height() >= h);
    }
    // No image: the legend alone.
    let picture = render(&GrayImage::new(0, 0), &empty_database(0, 0));
    assert!(picture.width() > 0 && picture.height() > 0);
}

#[test]
fn a_large_picture_uses_the_doubled_font() {
    let gray = GrayImage::from_pixel(1280, 960, image::Luma([200]));
    let picture = render(&gray, &empty_database(1280, 960));
    assert_eq!(
        find_text(&picture, "no object", 2.0 * TEXT_PX, palette::WHITE).len(),
        1
    );
    assert!(find_text(&picture, "no object", TEXT_PX, palette::WHITE).is_empty());
}

#[test]
fn encoded_png_decodes_to_the_same_picture() {
    let picture = render(&notched_block_image(), &notched_block_database());
    let bytes = encode_png(&picture);
    let decoded = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
        .map(|d| d.to_rgb8())
        .ok();
    assert_eq!(
        decoded.as_ref().map(|d| d.dimensions()),
        Some(picture.dimensions())
    );
    assert!(decoded.as_ref() == Some(&picture), "PNG is lossless");
    assert!(encode_png(&RgbImage::new(0, 3)).is_empty());
}

#[test]
fn rendering_is_deterministic() {
    let (gray, db) = (notched_block_image(), notched_block_database());
    assert_eq!(encode_png(&render(&gray, &db)), encode_png(&render(&gray, &db)));
}

/// Checks that `picture` survives PNG encoding and, when `GRASPD_OVERLAY_DIR` names a folder, writes
/// it there as `name` for a person to look at (`GRASPD_OVERLAY_DIR=/tmp cargo test --lib overlay`).
fn keep_for_inspection(name: &str, picture: &RgbImage) {
    let bytes = encode_png(picture);
    let decoded = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png).map(|d| d.to_rgb8());
    assert!(
        decoded.is_ok_and(|d| &d == picture),
        "{name}: the PNG decodes to the picture"
    );
    if let Some(dir) = std::env::var_os("GRASPD_OVERLAY_DIR") {
        let path = std::path::Path::new(&dir).join(name);
        assert!(
            std::fs::write(&path, &bytes).is_ok(),
            "{} is written",
            path.display()
        );
    }
}

/// Renders the overlay of the test object (`overlay_check.png`, see `keep_for_inspection`), and
/// the same plan cropped to 200 x 150, where the legend cannot avoid the object.
#[test]
fn overlay_of_the_test_object_and_its_crop_encode_losslessly() {
    let (gray, db) = (notched_block_image(), notched_block_database());
    let picture = render(&gray, &db);
    keep_for_inspection("overlay_check.png", &picture);
    let star = render(&star_image(), &star_database());
    keep_for_inspection("overlay_check_star.png", &star);
    let empty = render(&gray, &empty_database(320, 240));
    keep_for_inspection("overlay_check_empty.png", &empty);
    let big_star = star_database_zoomed(2.0);
    let big = render(&star_image_for(&big_star), &big_star);
    keep_for_inspection("overlay_check_star_big.png", &big);
    let (w, h) = (3 * picture.width(), 3 * picture.height());
    let zoomed = image::imageops::resize(&picture, w, h, image::imageops::FilterType::Nearest);
    keep_for_inspection("overlay_check_zoom.png", &zoomed);
    let small = image::imageops::crop_imm(&gray, 0, 0, 200, 150).to_image();
    let picture = render(&small, &db);
    keep_for_inspection("overlay_check_small.png", &picture);
}

/// Renders the overlays of real plans (a rectangle, the spoon and the notched bracket test images,
/// and the bracket enlarged 3x) as `overlay_grasps_*.png` (see `keep_for_inspection`).
#[test]
fn overlays_of_real_plans_encode_losslessly() {
    let params = PlanParams::default();
    let gray = rectangle_image();
    let db = crate::pipeline::plan_gray(&gray, None, &params);
    assert!(db.is_ok());
    if let Ok(db) = db {
        keep_for_inspection("overlay_grasps_rectangle.png", &render(&gray, &db));
    }
    for name in ["spoon", "bracket_notch", "hammer", "l_bracket", "ring", "wrench"] {
        let bytes = std::fs::read(format!("tests/data/images/{name}.png")).unwrap_or_default();
        let limits = crate::decode::DecodeLimits::default();
        let plan = crate::pipeline::plan_bytes(&bytes, None, &params, &limits);
        assert!(plan.is_ok(), "{name}");
        if let Ok(plan) = plan {
            let picture = render(&plan.gray, &plan.database);
            let (w, h) = (3 * picture.width(), 3 * picture.height());
            let zoomed = image::imageops::resize(&picture, w, h, image::imageops::FilterType::Nearest);
            keep_for_inspection(&format!("overlay_grasps_{name}_zoom.png"), &zoomed);
            keep_for_inspection(&format!("overlay_grasps_{name}.png"), &picture);
            let (w, h) = (3 * plan.gray.width(), 3 * plan.gray.height());
            // Smoothly enlarged, so the outline stays a curve rather than 3 px stairs.
            let big = image::imageops::resize(&plan.gray, w, h, image::imageops::FilterType::Triangle);
            let big_plan = crate::pipeline::plan_gray(&big, None, &params);
            if let (Ok(db), "bracket_notch") = (big_plan, name) {
                keep_for_inspection("overlay_grasps_bracket_notch_big.png", &render(&big, &db));
            }
        }
    }
}

/// A bracket: an L of two bars with a notch in the long bar, filling most of a `w` x `h` picture,
/// light on a dark background.
fn bracket_image(w: u32, h: u32) -> GrayImage {
    let (fw, fh) = (f64::from(w), f64::from(h));
    let outline = [
        (0.08, 0.15),
        (0.08, 0.88),
        (0.92, 0.88),
        (0.92, 0.62),
        (0.34, 0.62),
        (0.34, 0.40),
        (0.26, 0.40),
        (0.26, 0.15),
    ]
    .map(|(x, y)| p(x * fw, y * fh));
    GrayImage::from_fn(w, h, |x, y| {
        let centre = p(f64::from(x) + 0.5, f64::from(y) + 0.5);
        let inside = crate::geometry::point_in_polygon(centre, &outline);
        image::Luma([if inside { 210 } else { 35 }])
    })
}

/// Renders the overlays of real plans of [`bracket_image`] at 95 x 53, 640 x 480 and 1280 x 960 to
/// `overlay_size_*.png` (the tiny one also enlarged 4x; see `keep_for_inspection`).
#[test]
fn overlays_at_three_sizes_encode_losslessly() {
    for (w, h) in [(95, 53), (640, 480), (1280, 960)] {
        let gray = bracket_image(w, h);
        let db = crate::pipeline::plan_gray(&gray, None, &PlanParams::default());
        assert!(db.is_ok(), "{w}x{h} plans");
        let Ok(db) = db else { continue };
        let picture = render(&gray, &db);
        keep_for_inspection(&format!("overlay_size_{w}x{h}.png"), &picture);
        if w < 200 {
            let (zw, zh) = (4 * picture.width(), 4 * picture.height());
            let zoomed = image::imageops::resize(&picture, zw, zh, image::imageops::FilterType::Nearest);
            keep_for_inspection(&format!("overlay_size_{w}x{h}_zoom.png"), &zoomed);
        }
    }
}

fn arbitrary_database() -> impl Strategy<Value = GraspDatabase> {
    let coordinate = prop_oneof![
        8 => -60.0..120.0f64,
        1 => Just(f64::NAN),
        1 => Just(1e300),
    ];
    (
        prop::collection::vec((coordinate.clone(), coordinate), 0..12),
        any::<bool>(),
        0usize..3,
    )
        .prop_map(|(points, with_object, extra_objects)| {
            let mut db = notched_block_database();
            let vertices: Vec<Point2> = points.iter().map(|&(x, y)| p(x, y)).collect();
            let n = vertices.len();
            let segments: Vec<Segment> = (0..n)
                .map(|i| Segment {
                    start: vertices[i],
                    end: vertices[(i + 1) % n],
                    length_px: vertices[i].distance(vertices[(i + 1) % n]),
                    inward_normal: Vec2::new(0.0, 0.0),
                    fit_rms_px: 0.0,
                    first_point: 0,
                    point_count: 0,
                })
                .collect();
            let object = &mut db.objects[0];
            object.contour = ContourInfo {
                reflex: (0..n).map(|i| i % 3 == 0).collect(),
                vertices,
            };
            // Regions and exclusions keep pointing at the original eight segments on purpose.
            object.segments = numbered(segments);
            // Further objects: a copy under the same id, and one whose box reaches the far corner
            // of the u32 range.
            for k in 0..extra_objects {
                let mut extra = db.objects[0].clone();
                if k == 1 {
                    extra.id = 7;
                    extra.features.bbox = [u32::MAX - 5, 3, u32::MAX, u32::MAX];
                }
                db.objects.push(extra);
            }
            if !with_object {
                db.objects.clear();
            }
            db
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn any_database_on_any_small_picture_renders_with_the_image_at_its_size(
        db in arbitrary_database(),
        w in 1u32..48,
        h in 1u32..48,
    ) {
        let gray = GrayImage::from_pixel(w, h, image::Luma([90]));
        let picture = render(&gray, &db);
        prop_assert!(picture.width() > w && picture.height() >= h);
    }
}

/// The shapes of [`scene_image`]: outline (any orientation), grey value and label value, on a
/// 480 x 360 picture. Light and dark objects on a mid-grey table, separated by at least 40 px,
/// one of them small; the label values are not in area order, so ids differ from labels.
fn scene_shapes() -> Vec<(Vec<Point2>, u8, u8)> {
    let rectangle = |x0: f64, y0: f64, x1: f64, y1: f64| vec![p(x0, y0), p(x1, y0), p(x1, y1), p(x0, y1)];
    let pentagon: Vec<Point2> = (0..5)
        .map(|k| {
            let angle = -std::f64::consts::FRAC_PI_2 + f64::from(k) * 2.0 * std::f64::consts::PI / 5.0;
            p(350.0 + 55.0 * angle.cos(), 265.0 + 55.0 * angle.sin())
        })
        .collect();
    vec![
        (rectangle(30.0, 40.0, 180.0, 130.0), 225, 7),
        (vec![p(250.0, 35.0), p(420.0, 70.0), p(275.0, 160.0)], 25, 3),
        (rectangle(60.0, 200.0, 130.0, 270.0), 40, 9),
        (pentagon, 215, 1),
        (rectangle(190.0, 300.0, 225.0, 325.0), 30, 5),
    ]
}

/// A 480 x 360 table (grey 120, a gentle gradient) with the objects of [`scene_shapes`], and the
/// client label image naming them.
fn scene_image() -> (GrayImage, GrayImage) {
    let shapes = scene_shapes();
    let shape_at = |x: u32, y: u32| {
        let centre = p(f64::from(x) + 0.5, f64::from(y) + 0.5);
        shapes
            .iter()
            .find(|(outline, _, _)| crate::geometry::point_in_polygon(centre, outline))
    };
    let gray = GrayImage::from_fn(480, 360, |x, y| {
        let table = 110 + (x / 24) as u8;
        image::Luma([shape_at(x, y).map_or(table, |s| s.1)])
    });
    let labels = GrayImage::from_fn(480, 360, |x, y| image::Luma([shape_at(x, y).map_or(0, |s| s.2)]));
    (gray, labels)
}

/// The plan of [`scene_image`] by the real pipeline from its label image, with the scene's `best`
/// cut to 2 so that most objects show only their own best grasp.
fn scene_plan() -> GraspDatabase {
    let (gray, labels) = scene_image();
    let params = PlanParams {
        best: 2,
        ..PlanParams::default()
    };
    let db = crate::pipeline::plan_gray(&gray, Some(&labels), &params);
    assert!(db.is_ok(), "the scene plans");
    db.unwrap_or_else(|_| empty_database(480, 360))
}

/// Points every `step_px` along the closed polygon `vertices`.
fn along_polygon(vertices: &[Point2], step_px: f64) -> Vec<Point2> {
    let n = vertices.len();
    let mut points = Vec::new();
    for i in 0..n {
        let (a, b) = (vertices[i], vertices[(i + 1) % n]);
        let steps = (a.distance(b) / step_px).ceil().max(1.0) as usize;
        points.extend((0..steps).map(|k| a + (b - a) * (k as f64 / steps as f64)));
    }
    points
}

#[test]
fn the_scene_plan_has_five_objects_and_some_without_a_scene_best_grasp() {
    let db = scene_plan();
    assert_eq!(db.objects.len(), 5);
    assert_eq!(db.best.len(), 2);
    assert!(
        db.objects.iter().all(|o| !o.grasps.best.is_empty()),
        "every object has a grasp"
    );
    let without = db
        .objects
        .iter()
        .filter(|o| db.best.iter().all(|b| b.object != o.id))
        .count();
    assert!(without >= 3, "{without} objects have none of the 2 scene best");
}

#[test]
fn every_object_of_a_scene_is_outlined_and_its_id_written_above_it() {
    let (gray, _) = scene_image();
    let db = scene_plan();
    let picture = render(&gray, &db);
    let at = |q: Point2| picture[(q.x.floor() as u32, q.y.floor() as u32)];
    for o in &db.objects {
        // Every pixel on the polygon is drawn over (contour, regions, exclusions or markers), and
        // the contour's own colour shows somewhere.
        let points = along_polygon(&o.contour.vertices, 1.0);
        let bare: Vec<Point2> = points
            .iter()
            .copied()
            .filter(|&q| at(q) == dimmed(gray[(q.x.floor() as u32, q.y.floor() as u32)].0[0]))
            .collect();
        assert!(bare.is_empty(), "object {}: bare contour at {bare:?}", o.id);
        // Between a vertex's dot and the region that starts fr = 6 px from it only the contour
        // is drawn: 3.5 px from a corner its colour shows, exactly on a line inside a pixel
        // and at least half covering the pixels beside a line on their edge, blended over the
        // halo and the grey; either way green above red, blue above green (sky blue 86, 180, 233).
        let sky = |q: Point2| {
            let Rgb([r, g, b]) = at(q);
            g > r.saturating_add(30) && b > g
        };
        let near_corners: Vec<Point2> = o
            .segments
            .iter()
            .filter(|s| s.item.length_px > 12.0)
            .flat_map(|s| {
                let t = (s.item.end - s.item.start) / s.item.length_px;
                [s.item.start + t * 3.5, s.item.end - t * 3.5]
            })
            .collect();
        assert!(
            near_corners.iter().any(|&q| sky(q)),
            "object {} shows the contour colour at {near_corners:?}",
            o.id
        );
        let text = format!("#{}", o.id);
        let found = find_text(&picture, &text, TEXT_PX, palette::SKY_BLUE);
        assert_eq!(found.len(), 1, "{text} written once: {found:?}");
        let ink = text_ink(&text, TEXT_PX);
        let [x0, y0, x1, y1] = o.features.bbox.map(i64::from);
        let (x, y) = found[0];
        // The id's ink ends 4 px (the gap) to 4 + 2 px (the box's margin and anti-aliased rows)
        // above the box's top, and overlaps it horizontally.
        let (ink_bottom, ink_left, ink_right) = (y + ink.y1, x + ink.x0, x + ink.x1);
        assert!(
            ink_bottom <= y0 - 4 && ink_bottom >= y0 - 6 && ink_right > x0 && ink_left < x1,
            "{text} at {found:?}, object box {:?}",
            [x0, y0, x1, y1]
        );
    }
}

#[test]
fn the_scenes_top_grasp_is_highlighted_on_its_object_and_each_other_object_shows_its_best() {
    let (gray, _) = scene_image();
    let db = scene_plan();
    let picture = render(&gray, &db);
    let at = |q: Point2| picture[(q.x.floor() as u32, q.y.floor() as u32)];
    let top = db.best.first();
    assert!(top.is_some(), "the scene has a best grasp");
    let Some(top) = top else { return };
    let owner = db.object(top.object);
    assert!(owner.is_some(), "the top grasp's object is planned");
    let Some(owner) = owner else { return };
    // The contact dots of the top grasp are white and its rank "1" is written beside each, outside
    // its object (box grown by a label's reach) and nowhere else.
    let ones = find_text(&picture, "1", TEXT_PX, palette::BLACK);
    let [x0, y0, x1, y1] = owner.features.bbox.map(f64::from);
    let reach_px = 25.0;
    for c in top.grasp.contacts.iter() {
        assert_eq!(at(c.point), palette::WHITE, "top contact at {:?}", c.point);
        let near = ones
            .iter()
            .any(|&(x, y)| p(x as f64, y as f64).distance(c.point) <= reach_px);
        assert!(near, "a '1' within {reach_px} px of {:?}: {ones:?}", c.point);
    }
    for &(x, y) in &ones {
        let inside = (x0 - reach_px..=x1 + reach_px).contains(&(x as f64))
            && (y0 - reach_px..=y1 + reach_px).contains(&(y as f64));
        assert!(inside, "'1' at ({x}, {y}) is by object {}", owner.id);
    }
    // Every other object shows the contacts of its highest-ranked grasp in grey: one of the
    // scene's best or, without one, its own best.
    for o in db.objects.iter().filter(|o| o.id != owner.id) {
        let view = ObjectView::of(&db, o);
        assert_eq!(
            view.ranked.len(),
            db.best.iter().filter(|b| b.object == o.id).count().max(1)
        );
        let Some(&(_, grasp)) = view.ranked.first() else {
            panic!("object {} shows a grasp", o.id);
        };
        for c in grasp.contacts.iter() {
            assert_eq!(
                at(c.point),
                palette::GREY,
                "object {} contact at {:?}",
                o.id,
                c.point
            );
        }
    }
}

#[test]
fn an_objects_own_best_is_shown_only_when_none_of_the_scenes_best_is_on_it() {
    let db = scene_plan();
    for o in &db.objects {
        let view = ObjectView::of(&db, o);
        let scene_ranks: Vec<usize> = db
            .best
            .iter()
            .enumerate()
            .filter(|(_, b)| b.object == o.id)
            .map(|(i, _)| i + 1)
            .collect();
        let ranks: Vec<usize> = view.ranked.iter().map(|&(rank, _)| rank).collect();
        if scene_ranks.is_empty() {
            assert_eq!(ranks, [OWN_BEST], "object {}", o.id);
            assert!(
                std::ptr::eq(view.ranked[0].1, &o.grasps.best[0]),
                "object {}",
                o.id
            );
        } else {
            assert_eq!(ranks, scene_ranks, "object {}", o.id);
        }
    }
}

#[test]
fn the_legend_of_a_scene_counts_its_objects_and_sums_their_parts() {
    let (gray, _) = scene_image();
    let db = scene_plan();
    let picture = render(&gray, &db);
    let sum = |f: fn(&SceneObject) -> usize| db.objects.iter().map(f).sum::<usize>();
    for (label, count) in [
        ("objects", Some(5)),
        ("regions", Some(sum(|o| o.regions.len()))),
        ("segments", Some(sum(|o| o.segments.len()))),
        ("best grasps", Some(2)),
    ] {
        assert_eq!(
            legend_row(&picture, label, count, palette::WHITE),
            Some(true),
            "{label}"
        );
    }
    assert!(db.counts.triplets > 0 && db.counts.valid > 0);
    assert_eq!(db.counts.triplets, sum(|o| o.counts.triplets));
    for (label, count) in [
        ("triplets", db.counts.triplets),
        ("valid", db.counts.valid),
        ("rejected", db.counts.rejected),
    ] {
        assert_eq!(
            legend_row(&picture, label, Some(count), legend::TALLY_COLOUR),
            Some(true),
            "{label}"
        );
    }
}

/// Renders the scene's overlay (`overlay_scene.png`), its 2x enlargement, and the plan of the same
/// picture by Otsu segmentation, which takes one polarity as object (see `keep_for_inspection`).
#[test]
fn overlays_of_a_scene_encode_losslessly() {
    let (gray, _) = scene_image();
    let picture = render(&gray, &scene_plan());
    keep_for_inspection("overlay_scene.png", &picture);
    let (w, h) = (2 * picture.width(), 2 * picture.height());
    let zoomed = image::imageops::resize(&picture, w, h, image::imageops::FilterType::Nearest);
    keep_for_inspection("overlay_scene_zoom.png", &zoomed);
    let otsu = crate::pipeline::plan_gray(&gray, None, &PlanParams::default());
    assert!(otsu.is_ok(), "the scene plans by Otsu");
    if let Ok(db) = otsu {
        keep_for_inspection("overlay_scene_otsu.png", &render(&gray, &db));
    }
}
