//! Instruction counts of the segmentations: decodes an RGB picture (argument 1; optional argument 3,
//! the empty scene for the reference path) and runs `surface_mask` (or `reference_mask`) COUNT
//! times (argument 2, default 1). Run under callgrind at two counts; the difference divided by the
//! count difference is the instructions per call, free of decoding and start-up (`MASK_OUT=m.png`
//! also writes the last mask):
//!
//! ```text
//! cargo build --release --example segment_instructions
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/examples/segment_instructions scene.png 1
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/examples/segment_instructions scene.png 6
//! ```

use graspd::scene::reference::reference_mask;
use graspd::scene::surface::{SurfaceSettings, surface_mask};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .ok_or("usage: segment_instructions PICTURE [COUNT] [BACKGROUND]")?;
    let count: usize = args.next().map(|c| c.parse()).transpose()?.unwrap_or(1);
    let rgb = image::open(&path)?.to_rgb8();
    let background = args
        .next()
        .map(|b| image::open(b).map(|i| i.to_rgb8()))
        .transpose()?;
    let settings = SurfaceSettings::default();
    let mut last = None;
    for _ in 0..count {
        let outcome = match &background {
            Some(b) => reference_mask(&rgb, b, &settings)?,
            None => surface_mask(&rgb, &settings),
        };
        last = Some(std::hint::black_box(outcome));
    }
    let Some(outcome) = last else {
        return Ok(());
    };
    println!(
        "{}x{}: {} object pixels, noise {:.2}, threshold {:.2}, {count} runs, warnings {:?}",
        rgb.width(),
        rgb.height(),
        outcome.mask.count(),
        outcome.noise,
        outcome.threshold,
        outcome.warnings
    );
    // MASK_OUT=file.png writes the last mask (255 = object) to look at.
    if let Some(out) = std::env::var_os("MASK_OUT") {
        let bytes = outcome.mask.as_bytes().iter().map(|&v| v * 255).collect();
        image::GrayImage::from_raw(rgb.width(), rgb.height(), bytes)
            .ok_or("mask size")?
            .save(out)?;
    }
    Ok(())
}
