//! Scenes of several objects through the public entry point: ids by area, the selection
//! parameters (`objects`, `at`, `max_objects`), the border rule, holes, label-image masks, and
//! touching coins split into one object each.

use crate::helpers::{data_dir, encode, png_bytes};
use crate::scene_eval::{Labels, match_objects, plan_scene_folder, scene_folders};
use graspd::database::GraspDatabase;
use graspd::decode::DecodeLimits;
use graspd::params::PlanParams;
use graspd::pipeline::plan_bytes;
use graspd::regions::ExclusionReason;
use image::{DynamicImage, GrayImage, ImageBuffer, ImageFormat, Luma, Rgb, RgbImage};

/// Axis-aligned rectangles `[x0, y0, x1, y1)` of the test scene, drawn white on black; their
/// areas differ, so their ids are their order by area: 0 (4800 px), 1 (3600 px), then 3 (2400 px,
/// touching the left edge, so background unless `border_objects=keep`) and 2 (1600 px).
const RECTS: [[u32; 4]; 4] = [
    [150, 20, 230, 80],
    [20, 20, 80, 80],
    [40, 120, 80, 160],
    [0, 170, 40, 230],
];

fn in_rect(r: [u32; 4], x: u32, y: u32) -> bool {
    (r[0]..r[2]).contains(&x) && (r[1]..r[3]).contains(&y)
}

fn scene() -> GrayImage {
    GrayImage::from_fn(260, 240, |x, y| {
        Luma([if RECTS.iter().any(|&r| in_rect(r, x, y)) {
            230
        } else {
            20
        }])
    })
}

fn plan_with(bytes: &[u8], mask: Option<&[u8]>, pairs: &[(&str, &str)]) -> GraspDatabase {
    let params = PlanParams::from_pairs(pairs.iter().copied()).expect("valid test parameters");
    plan_bytes(bytes, mask, &params, &DecodeLimits::default())
        .expect("the scene plans")
        .database
}

/// Each object's bbox, by id.
fn boxes(db: &GraspDatabase) -> Vec<(usize, [u32; 4])> {
    db.objects.iter().map(|o| (o.id, o.features.bbox)).collect()
}

fn codes(db: &GraspDatabase) -> Vec<&'static str> {
    db.warnings.iter().map(|w| w.code).collect()
}

#[test]
fn every_separate_object_is_planned_largest_first_and_the_one_on_the_border_is_background() {
    let db = plan_with(&png_bytes(&scene()), None, &[]);
    assert_eq!(boxes(&db), vec![(0, RECTS[0]), (1, RECTS[1]), (2, RECTS[2])]);
    assert_eq!(
        (
            db.counts.objects_found,
            db.counts.objects_planned,
            db.counts.border_dropped
        ),
        (3, 3, 1)
    );
    for o in &db.objects {
        assert_eq!(o.segments.len(), 4, "object {}", o.id);
        assert!(o.counts.valid > 0, "object {}", o.id);
    }
    assert_eq!(
        db.counts.valid,
        db.objects.iter().map(|o| o.counts.valid).sum::<usize>()
    );
    // The scene's best: the top of every object's best, each naming its object.
    assert_eq!(db.best.len(), 5);
    let scores: Vec<f64> = db.best.iter().map(|b| b.grasp.quality().unwrap().score).collect();
    assert!(scores.windows(2).all(|w| w[0] >= w[1]), "{scores:?}");
    for b in &db.best {
        let own = &db.object(b.object).expect("a planned object").grasps.best;
        assert!(
            own.contains(&b.grasp),
            "grasp {} of object {}",
            b.grasp.id,
            b.object
        );
    }
    let top_of_each = db
        .objects
        .iter()
        .map(|o| o.grasps.best[0].quality().unwrap().score)
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(scores[0], top_of_each);
}

#[test]
fn border_objects_keep_plans_the_cut_object_with_a_warning_naming_it() {
    let db = plan_with(&png_bytes(&scene()), None, &[("border_objects", "keep")]);
    assert_eq!(db.objects.len(), 4);
    assert_eq!(db.objects[2].features.bbox, RECTS[3]);
    let warning = db
        .warnings
        .iter()
        .find(|w| w.code == "object_touches_border")
        .expect("a border warning");
    assert_eq!(warning.object, Some(2));
    // The cut runs along x = 0: that segment is the picture's, and no region or contact is on it.
    let cut = &db.objects[2];
    let on_edge: Vec<usize> = cut
        .segments
        .iter()
        .filter(|s| s.item.start.x.abs() < 1e-9 && s.item.end.x.abs() < 1e-9)
        .map(|s| s.id)
        .collect();
    assert_eq!(on_edge.len(), 1, "{:?}", cut.segments);
    assert!(
        cut.excluded_segments
            .iter()
            .any(|e| e.segment == on_edge[0] && e.reason == ExclusionReason::PictureEdge),
        "{:?}",
        cut.excluded_segments
    );
    assert!(cut.regions.iter().all(|r| r.item.segment != on_edge[0]));
    assert!(!cut.regions.is_empty(), "its three real sides carry regions");
    let contacts = cut.grasps.valid.iter().flat_map(|g| g.contacts.iter());
    assert!(contacts.clone().count() > 0, "the cut object is still grasped");
    for c in contacts {
        assert!(c.point.x >= 1.0, "a contact on the picture's edge: {c:?}");
    }
    // The objects inside the picture keep a region on every segment long enough for a finger.
    for o in db.objects.iter().filter(|o| o.id != 2) {
        assert!(
            o.excluded_segments
                .iter()
                .all(|e| e.reason != ExclusionReason::PictureEdge)
        );
    }
}

#[test]
fn at_plans_only_the_object_under_the_pixel_with_the_id_it_has_among_all() {
    let bytes = png_bytes(&scene());
    let db = plan_with(&bytes, None, &[("at", "50,50")]);
    assert_eq!(boxes(&db), vec![(1, RECTS[1])]);
    assert_eq!(db.counts.objects_found, 3);
    assert!(db.best.iter().all(|b| b.object == 1));

    let nothing = plan_with(&bytes, None, &[("at", "120,200")]);
    assert!(nothing.objects.is_empty() && nothing.best.is_empty());
    assert_eq!(codes(&nothing), vec!["no_object_at"]);

    let params = PlanParams::from_pairs([("at", "260,10")]).unwrap();
    let err = plan_bytes(&bytes, None, &params, &DecodeLimits::default()).unwrap_err();
    assert_eq!(err.code(), "at_outside_image");
    assert!(
        err.to_string().contains("260,10") && err.to_string().contains("260x240"),
        "{err}"
    );
}

#[test]
fn largest_and_max_objects_keep_the_largest_ids() {
    let bytes = png_bytes(&scene());
    let largest = plan_with(&bytes, None, &[("objects", "largest")]);
    assert_eq!(boxes(&largest), vec![(0, RECTS[0])]);
    assert!(largest.warnings.is_empty(), "{:?}", largest.warnings);
    let two = plan_with(&bytes, None, &[("max_objects", "2")]);
    assert_eq!(boxes(&two), vec![(0, RECTS[0]), (1, RECTS[1])]);
    assert_eq!(codes(&two), vec!["max_objects_reached"]);
}

#[test]
fn a_part_inside_a_rings_hole_belongs_to_the_ring() {
    // A ring (outer radius 60, inner 35) with a 20 px square in its hole, and a separate square.
    let image = GrayImage::from_fn(260, 160, |x, y| {
        let (dx, dy) = (x as f64 + 0.5 - 80.0, y as f64 + 0.5 - 80.0);
        let r = (dx * dx + dy * dy).sqrt();
        let ring = (35.0..60.0).contains(&r);
        let inner = (70..90).contains(&x) && (70..90).contains(&y);
        let other = (180..230).contains(&x) && (50..110).contains(&y);
        Luma([if ring || inner || other { 220 } else { 30 }])
    });
    let db = plan_with(&png_bytes(&image), None, &[("blur_sigma", "0")]);
    assert_eq!(db.objects.len(), 2, "{:?}", boxes(&db));
    let ring = &db.objects[0];
    // The filled disc: pi 60^2 = 11310 px (tolerance 1 % for the rasterised edge).
    assert!(
        (ring.features.area_px - std::f64::consts::PI * 3600.0).abs() < 113.0,
        "{}",
        ring.features.area_px
    );
}

#[test]
fn label_images_give_one_object_per_value_in_eight_and_sixteen_bits_and_in_colour() {
    let image = png_bytes(&GrayImage::from_pixel(260, 240, Luma([128])));
    let label_of = |x: u32, y: u32| -> u16 {
        RECTS
            .iter()
            .position(|&r| in_rect(r, x, y))
            .map_or(0, |i| [7u16, 3, 900, 12][i])
    };
    let sixteen: ImageBuffer<Luma<u16>, Vec<u16>> =
        ImageBuffer::from_fn(260, 240, |x, y| Luma([label_of(x, y)]));
    let eight = GrayImage::from_fn(260, 240, |x, y| Luma([(label_of(x, y) % 250) as u8]));
    let colour = RgbImage::from_fn(260, 240, |x, y| {
        let l = label_of(x, y);
        Rgb([(l % 256) as u8, (l / 256) as u8, u8::from(l == 12) * 40])
    });
    for (name, mask, labels) in [
        (
            "16-bit",
            encode(DynamicImage::ImageLuma16(sixteen), ImageFormat::Png),
            [7u32, 3, 900, 12],
        ),
        ("8-bit", png_bytes(&eight), [7, 3, 150, 12]),
        (
            "colour",
            encode(DynamicImage::ImageRgb8(colour), ImageFormat::Png),
            [
                7 << 16,
                3 << 16,
                (900 % 256) << 16 | (900 / 256) << 8,
                12 << 16 | 40,
            ],
        ),
    ] {
        let db = plan_with(&image, Some(&mask), &[]);
        // The client's own objects are kept at the border: its labels are its decision.
        let got: Vec<(usize, Option<u32>, [u32; 4])> = db
            .objects
            .iter()
            .map(|o| (o.id, o.label, o.features.bbox))
            .collect();
        assert_eq!(
            got,
            vec![
                (0, Some(labels[0]), RECTS[0]),
                (1, Some(labels[1]), RECTS[1]),
                (2, Some(labels[3]), RECTS[3]),
                (3, Some(labels[2]), RECTS[2]),
            ],
            "{name}"
        );
    }
}

#[test]
fn a_binary_mask_is_one_object_and_a_label_in_pieces_plans_its_largest() {
    let image = png_bytes(&GrayImage::from_pixel(260, 240, Luma([128])));
    let binary = GrayImage::from_fn(260, 240, |x, y| {
        Luma([if RECTS[..3].iter().any(|&r| in_rect(r, x, y)) {
            255
        } else {
            0
        }])
    });
    let db = plan_with(&image, Some(&png_bytes(&binary)), &[]);
    assert_eq!(boxes(&db), vec![(0, RECTS[0])]);
    assert_eq!(db.objects[0].label, Some(255));
    assert_eq!(codes(&db), vec!["label_split"]);
    // A lossy mask cannot carry labels: it is read as binary, whatever its edges hold.
    let jpeg = encode(DynamicImage::ImageLuma8(binary), ImageFormat::Jpeg);
    let db = plan_with(&image, Some(&jpeg), &[]);
    assert_eq!(db.objects.len(), 1);
    assert_eq!(db.objects[0].label, Some(1));
    let [x0, y0, x1, y1] = db.objects[0].features.bbox;
    assert!(x0.abs_diff(150) <= 1 && y0.abs_diff(20) <= 1 && x1.abs_diff(230) <= 1 && y1.abs_diff(80) <= 1);
}

#[test]
fn objects_cut_by_the_roi_are_background_like_those_cut_by_the_image() {
    // The roi cuts rectangle 0 (x 150..230) at x = 200 and holds rectangles 1 and 2 whole.
    let db = plan_with(&png_bytes(&scene()), None, &[("roi", "10,10,200,200")]);
    assert_eq!(boxes(&db), vec![(0, RECTS[1]), (1, RECTS[2])]);
    // Rectangle 0 cut at x = 200, rectangle 3 at x = 10 and y = 200.
    assert_eq!(db.counts.border_dropped, 2);
}

#[test]
fn touching_coins_on_cloth_are_one_object_each() {
    // 24 coins; two pairs touch and two lie 3 px apart. The surface window is set narrower than
    // the gaps between coins: the default (half the shorter side) takes the cloth among them for
    // one object (scene_accuracy's coins_cloth row).
    let folders = scene_folders(&data_dir().join("scenes"));
    let coins = folders
        .iter()
        .find(|f| f.name == "coins_cloth")
        .expect("tests/data/scenes/coins_cloth");
    let labels = Labels::read(&coins.dir.join("labels.png"));
    assert_eq!(labels.instances(), 24);
    let plan = |split: &str| {
        let params = PlanParams::from_pairs([
            ("max_valid", "0"),
            ("surface_scale_px", "60"),
            ("split_touching", split),
        ])
        .expect("valid parameters");
        let ours = plan_scene_folder(coins, &params, true);
        (match_objects(&ours.objects, &labels).len(), ours.objects.len())
    };
    let (matched, returned) = plan("on");
    assert!(
        matched >= 22,
        "{matched} of 24 coins found at IoU >= 0.5 ({returned} objects returned)"
    );
    let (matched_whole, returned_whole) = plan("off");
    assert!(
        matched_whole < matched && returned_whole < returned,
        "split_touching=off: {matched_whole} coins of {returned_whole} objects; on: {matched} of {returned}"
    );
}

#[test]
fn a_client_mask_of_touching_coins_is_one_object() {
    // Two discs overlapping by 2 px: segmented, two objects; as the client's mask, its decision.
    let coins = |x: u32, y: u32| {
        let (x, y) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
        (x - 80.0).powi(2) + (y - 60.0).powi(2) <= 400.0 || (x - 118.0).powi(2) + (y - 60.0).powi(2) <= 400.0
    };
    let picture = GrayImage::from_fn(200, 120, |x, y| Luma([if coins(x, y) { 220 } else { 30 }]));
    let mask = GrayImage::from_fn(200, 120, |x, y| Luma([if coins(x, y) { 255 } else { 0 }]));
    assert_eq!(plan_with(&png_bytes(&picture), None, &[]).objects.len(), 2);
    let db = plan_with(&png_bytes(&picture), Some(&png_bytes(&mask)), &[]);
    assert_eq!(db.objects.len(), 1);
    assert_eq!(db.objects[0].label, Some(255));
}
