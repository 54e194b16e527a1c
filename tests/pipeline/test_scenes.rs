//! The committed test scenes are what `cargo run --example test_scenes` draws now: each PNG under
//! `tests/data/scenes/<name>/` holds exactly the pixels of its drawing; and the drawings are what
//! tests/data/README.md says (every part labelled and clear of the border, the empty scenes of the
//! fixed cells differing from the full ones by noise alone away from the parts).

#[path = "../../examples/test_scenes/draw.rs"]
mod draw;
// The scene drawing's shapes and generator: the single-object drawing, loaded once by test_images.
use crate::test_images::draw as single;

use crate::helpers::data_dir;
use image::{GrayImage, RgbImage};
use std::path::Path;

fn open(path: &Path) -> image::DynamicImage {
    image::open(path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (cargo run --example test_scenes writes it)",
            path.display()
        )
    })
}

/// How many pixels differ, and the first one that does (x, y).
fn differences<'a>(
    a: impl Iterator<Item = &'a [u8]>,
    b: impl Iterator<Item = &'a [u8]>,
    width: u32,
) -> (usize, Option<(u32, u32)>) {
    let mut count = 0;
    let mut first = None;
    for (i, (pa, pb)) in a.zip(b).enumerate() {
        if pa != pb {
            count += 1;
            first.get_or_insert((i as u32 % width, i as u32 / width));
        }
    }
    (count, first)
}

fn assert_same_rgb(path: &Path, drawn: &RgbImage) {
    let file = open(path);
    assert_eq!(file.color(), image::ColorType::Rgb8, "{}", path.display());
    let file = file.to_rgb8();
    assert_eq!(file.dimensions(), drawn.dimensions(), "{}", path.display());
    let (count, first) = differences(file.as_raw().chunks(3), drawn.as_raw().chunks(3), drawn.width());
    assert!(
        count == 0,
        "{}: {count} pixels differ from the drawing, first at {first:?}; regenerate with \
         `cargo run --example test_scenes` if the drawing changed on purpose",
        path.display()
    );
}

fn assert_same_gray(path: &Path, drawn: &GrayImage) {
    let file = open(path);
    assert_eq!(file.color(), image::ColorType::L8, "{}", path.display());
    let file = file.to_luma8();
    assert_eq!(file.dimensions(), drawn.dimensions(), "{}", path.display());
    let (count, first) = differences(file.as_raw().chunks(1), drawn.as_raw().chunks(1), drawn.width());
    assert!(
        count == 0,
        "{}: {count} pixels differ from the drawing, first at {first:?}; regenerate with \
         `cargo run --example test_scenes` if the drawing changed on purpose",
        path.display()
    );
}

#[test]
fn the_committed_test_scenes_are_what_the_example_draws() {
    let scenes = draw::scenes();
    assert_eq!(scenes.len(), 6);
    for scene in scenes {
        let dir = data_dir().join("scenes").join(scene.name);
        assert_same_rgb(&dir.join("rgb.png"), &scene.render());
        assert_same_gray(&dir.join("labels.png"), &scene.labels());
        let background = dir.join("background.png");
        match scene.background() {
            Some(drawn) => assert_same_rgb(&background, &drawn),
            None => assert!(!background.exists(), "{}: not drawn", background.display()),
        }
    }
}

#[test]
fn every_part_of_every_scene_is_labelled_and_clear_of_the_border() {
    for scene in draw::scenes() {
        let labels = scene.labels();
        let mut areas = vec![0usize; scene.parts.len() + 1];
        for (x, y, p) in labels.enumerate_pixels() {
            let label = usize::from(p[0]);
            assert!(label < areas.len(), "{}: label {label}", scene.name);
            areas[label] += 1;
            // 10 px of table all round: border clearing must not remove a part.
            let inside = x >= 10 && y >= 10 && x + 10 < labels.width() && y + 10 < labels.height();
            assert!(label == 0 || inside, "{}: part {label} at ({x}, {y})", scene.name);
        }
        for (label, &area) in areas.iter().enumerate().skip(1) {
            // The smallest parts are the 14 px coins: pi 14^2 = 616 px.
            assert!(area >= 600, "{}: part {label} has {area} px", scene.name);
        }
    }
}

#[test]
fn the_empty_scene_of_a_fixed_cell_differs_from_the_scene_by_noise_away_from_the_parts() {
    let mut fixed_cells = 0;
    for scene in draw::scenes() {
        let Some(empty) = scene.background() else {
            continue;
        };
        fixed_cells += 1;
        let (full, labels) = (scene.render(), scene.labels());
        // Away from parts and shadows: 24 px from every labelled pixel (shadow offsets are <= 13 px).
        let dilated = imageproc::distance_transform::distance_transform(
            &GrayImage::from_fn(labels.width(), labels.height(), |x, y| {
                image::Luma([u8::from(labels.get_pixel(x, y)[0] > 0)])
            }),
            imageproc::distance_transform::Norm::LInf,
        );
        let (mut sum, mut count) = (0u64, 0u64);
        for (x, y, d) in dilated.enumerate_pixels() {
            if d[0] > 24 {
                let (a, b) = (full.get_pixel(x, y).0, empty.get_pixel(x, y).0);
                sum += (0..3).map(|k| u64::from(a[k].abs_diff(b[k]))).sum::<u64>();
                count += 3;
            }
        }
        let mean = sum as f64 / count as f64;
        // Two independent N(0, 2^2) samples differ by 2 sqrt(2) sqrt(2 / pi) = 2.26 levels on
        // average; another texture or light would add tens of levels. Tolerance: 1.8 to 2.8.
        assert!(
            (1.8..2.8).contains(&mean),
            "{}: mean difference {mean:.2} levels away from the parts",
            scene.name
        );
    }
    assert_eq!(fixed_cells, 2);
}
