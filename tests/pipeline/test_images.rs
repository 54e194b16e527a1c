//! The committed test images are what `cargo run --example test_images` draws now: each PNG under
//! `tests/data/images/` and `tests/data/masks/` holds exactly the pixels of its drawing, and the
//! Python client's JPEG is the spoon.

#[path = "../../examples/test_images/draw.rs"]
pub(crate) mod draw;

use crate::helpers::data_dir;
use image::GrayImage;
use std::path::Path;

fn committed(path: &Path) -> GrayImage {
    image::open(path)
        .unwrap_or_else(|e| {
            panic!(
                "{}: {e} (cargo run --example test_images writes it)",
                path.display()
            )
        })
        .to_luma8()
}

/// How many pixels differ, and the first one that does.
fn differences(a: &GrayImage, b: &GrayImage) -> (usize, Option<(u32, u32, u8, u8)>) {
    let mut count = 0;
    let mut first = None;
    for (x, y, pa) in a.enumerate_pixels() {
        let pb = b.get_pixel(x, y);
        if pa != pb {
            count += 1;
            first.get_or_insert((x, y, pa[0], pb[0]));
        }
    }
    (count, first)
}

#[test]
fn the_committed_test_images_and_masks_are_what_the_example_draws() {
    let images = draw::test_images();
    assert_eq!(images.len(), 6);
    for image in images {
        for (dir, drawn) in [("images", image.render()), ("masks", image.mask())] {
            let path = data_dir().join(dir).join(format!("{}.png", image.name));
            let file = committed(&path);
            assert_eq!(file.dimensions(), drawn.dimensions(), "{}", path.display());
            let (count, first) = differences(&file, &drawn);
            assert!(
                count == 0,
                "{}: {count} pixels differ from the drawing, first (x, y, file, drawn) {first:?}; \
                 regenerate with `cargo run --example test_images` if the drawing changed on purpose",
                path.display()
            );
        }
    }
}

#[test]
fn the_test_images_have_grey_edges_and_noise_and_their_masks_are_binary() {
    for image in draw::test_images() {
        let picture = image.render();
        let levels: std::collections::BTreeSet<u8> = picture.pixels().map(|p| p[0]).collect();
        // Two noisy plateaus alone give about 2 x 6 sigma = 36 levels; edges fill the range between.
        assert!(
            levels.len() > 100,
            "{}: only {} grey levels",
            image.name,
            levels.len()
        );
        let mask = image.mask();
        assert!(mask.pixels().all(|p| p[0] == 0 || p[0] == 255), "{}", image.name);
        let object = mask.pixels().filter(|p| p[0] == 255).count();
        let total = (mask.width() * mask.height()) as usize;
        assert!(
            object > total / 20 && object < total / 2,
            "{}: {object} of {total}",
            image.name
        );
    }
}

#[test]
fn the_python_clients_jpeg_is_the_spoon() {
    let spoon = draw::test_images()
        .into_iter()
        .find(|i| i.name == "spoon")
        .expect("a spoon")
        .render();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("clients/python/tests/data/spoon.jpg");
    let jpeg = committed(&path);
    assert_eq!(jpeg.dimensions(), spoon.dimensions());
    // JPEG at quality 90 is lossy: mean absolute difference under 3 grey levels.
    let sum: u64 = jpeg
        .pixels()
        .zip(spoon.pixels())
        .map(|(a, b)| u64::from(a[0].abs_diff(b[0])))
        .sum();
    let mean = sum as f64 / f64::from(spoon.width() * spoon.height());
    assert!(mean < 3.0, "{}: mean difference {mean:.2} levels", path.display());
}
