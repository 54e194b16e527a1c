//! Pipeline benchmark: each stage on silhouettes and a photo at 640x480 and 1280x960, with decoding
//! measured in the same run as the baseline.
//!
//! `cargo bench --bench pipeline` runs criterion, then prints a table of medians per stage and the
//! ratio (vision stages after decoding, `pipeline::vision`) / (decode). Grasp planning has its own
//! benchmark (`grasps`). Inputs: the project's hammer test image (tests/data/images/hammer.png,
//! 640x480, grey edges and noise; scaled smoothly to 1280x960); and when ../shared/data exists, the
//! real MPEG-7 hammer silhouette scaled with nearest-neighbour (so it stays binary) onto the same
//! canvases, and a real photo (Middlebury Adirondack) resized to the same sizes.

mod common;
mod imageproc_vs_ours;
mod images;

use common::{manifest, median_ms};
use criterion::{BenchmarkId, Criterion};
use graspd::contour::{object_features, trace_outer_boundary};
use graspd::decode::{DecodeLimits, decode_gray};
use graspd::mask::object_mask;
use graspd::params::PlanParams;
use graspd::pipeline::vision;
use graspd::polygon::approximate;
use graspd::regions::grasping_regions;
use image::GrayImage;
use image::imageops::FilterType;
use images::{png, shared_silhouette, silhouette_on_canvas, test_image_on_canvas};
use std::hint::black_box;
use std::time::Duration;

const SIZES: &[(u32, u32)] = &[(640, 480), (1280, 960)];

struct Input {
    name: String,
    png: Vec<u8>,
    gray: GrayImage,
}

fn inputs() -> Vec<Input> {
    let mut out = Vec::new();
    let silhouette = shared_silhouette("hammer-1");
    let photo = manifest().join("../shared/data/stereo_middeval3_q/Adirondack/im0.png");
    for &(w, h) in SIZES {
        let gray = test_image_on_canvas("hammer", w, h);
        out.push(Input {
            name: format!("hammer_{w}x{h}"),
            png: png(&gray),
            gray,
        });
        if let Some(silhouette) = &silhouette {
            let gray = silhouette_on_canvas(silhouette, w, h);
            out.push(Input {
                name: format!("silhouette_{w}x{h}"),
                png: png(&gray),
                gray,
            });
        }
        if photo.exists() {
            let gray = image::imageops::resize(
                &image::open(&photo).expect("photo decodes").to_luma8(),
                w,
                h,
                FilterType::Triangle,
            );
            out.push(Input {
                name: format!("photo_{w}x{h}"),
                png: png(&gray),
                gray,
            });
        }
    }
    out
}

const STAGES: &[&str] = &["decode", "mask", "contour", "polygon", "regions", "after_decode"];

fn bench(c: &mut Criterion, inputs: &[Input]) {
    let params = PlanParams::default();
    let limits = DecodeLimits::default();
    for input in inputs {
        let mut g = c.benchmark_group(&input.name);
        g.sample_size(30)
            .measurement_time(Duration::from_secs(2))
            .warm_up_time(Duration::from_millis(500));
        let object = object_mask(&input.gray, None, &params)
            .expect("plans")
            .object
            .expect("an object");
        let contour = trace_outer_boundary(&object).expect("a contour");
        let polygon = approximate(&contour, params.fit_tolerance_px, params.merge_angle_rad());
        g.bench_function(BenchmarkId::from_parameter("decode"), |b| {
            b.iter(|| decode_gray(black_box(&input.png), &limits).expect("decodes"))
        });
        g.bench_function(BenchmarkId::from_parameter("mask"), |b| {
            b.iter(|| object_mask(black_box(&input.gray), None, &params).expect("masks"))
        });
        g.bench_function(BenchmarkId::from_parameter("contour"), |b| {
            b.iter(|| {
                trace_outer_boundary(black_box(&object))
                    .as_ref()
                    .and_then(object_features)
            })
        });
        g.bench_function(BenchmarkId::from_parameter("polygon"), |b| {
            b.iter(|| {
                approximate(
                    black_box(&contour),
                    params.fit_tolerance_px,
                    params.merge_angle_rad(),
                )
            })
        });
        g.bench_function(BenchmarkId::from_parameter("regions"), |b| {
            b.iter(|| grasping_regions(black_box(&polygon), params.finger_radius_px))
        });
        let picture = common::picture_of(&input.gray);
        g.bench_function(BenchmarkId::from_parameter("after_decode"), |b| {
            b.iter(|| vision(common::scene_input(black_box(&picture)), &params).expect("plans"))
        });
        g.finish();
    }
}

/// The "imageproc vs ours" group (tests/benches/imageproc_vs_ours.rs): runs unless a filter is
/// given that does not name it (`cargo bench --bench pipeline -- imageproc` runs it alone).
fn imageproc_vs_ours_group() {
    let filters: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with('-')).collect();
    if !filters.is_empty() && !filters.iter().any(|f| f.contains("imageproc")) {
        return;
    }
    let photo = manifest().join("../shared/data/stereo_middeval3_q/Adirondack/im0.png");
    let inputs = imageproc_vs_ours::inputs(SIZES, &photo);
    let rows = imageproc_vs_ours::run(&inputs);
    if !imageproc_vs_ours::is_callgrind_child() {
        imageproc_vs_ours::print(&rows);
    }
}

fn main() {
    if imageproc_vs_ours::is_callgrind_child() {
        imageproc_vs_ours_group();
        return;
    }
    let inputs = inputs();
    let mut c = Criterion::default().configure_from_args();
    bench(&mut c, &inputs);
    overlay_primitives(&mut c);
    c.final_summary();
    overlay_primitives_table();

    println!("\nmedians in ms; ratio = (pipeline after decoding) / decode");
    println!(
        "{:<22} {:>9} {:>9} {:>9} {:>9} {:>9} {:>12} {:>7}",
        "input", "decode", "mask", "contour", "polygon", "regions", "after_decode", "ratio"
    );
    for input in &inputs {
        let m: Vec<Option<f64>> = STAGES.iter().map(|s| median_ms(&input.name, s)).collect();
        let cell = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.3}"));
        let ratio = match (m[5], m[0]) {
            (Some(a), Some(d)) if d > 0.0 => format!("{:.2}", a / d),
            _ => "-".into(),
        };
        println!(
            "{:<22} {:>9} {:>9} {:>9} {:>9} {:>9} {:>12} {:>7}",
            input.name,
            cell(m[0]),
            cell(m[1]),
            cell(m[2]),
            cell(m[3]),
            cell(m[4]),
            cell(m[5]),
            ratio
        );
    }
    imageproc_vs_ours_group();
}

/// The overlay's drawing primitives against imageproc's drawing module on a 640x480 picture: each
/// pair draws the same shapes (segments and discs at pixel centres, opaque rectangles), once with
/// `overlay::canvas` and once with imageproc; the table gives both times and how the pictures differ.
mod overlay_bench {
    use graspd::geometry::Point2;
    use graspd::overlay::canvas::{Canvas, PixelRect};
    use image::{Rgb, RgbImage};
    use imageproc::drawing::{
        draw_antialiased_line_segment_mut, draw_filled_circle_mut, draw_filled_rect_mut,
    };
    use imageproc::pixelops::interpolate;
    use imageproc::rect::Rect;

    pub const GROUP: &str = "overlay_imageproc_vs_ours";
    pub const PAIRS: &[&str] = &["line_1px", "disc_r3", "rect_opaque"];
    const COLOUR: Rgb<u8> = Rgb([86, 180, 233]);

    pub fn background() -> RgbImage {
        RgbImage::from_fn(640, 480, |x, y| Rgb([(40 + x / 8) as u8, (40 + y / 8) as u8, 90]))
    }

    /// 200 fixed segments between integer pixel positions, and 200 centres.
    fn points() -> Vec<(i32, i32, i32, i32)> {
        (0..200)
            .map(|k: i32| {
                let (a, b) = ((k * 37) % 620 + 10, (k * 53) % 460 + 10);
                (a, b, (a + 97 * k) % 620 + 10, (b + 61 * k) % 460 + 10)
            })
            .collect()
    }

    pub fn ours(name: &str, picture: RgbImage) -> RgbImage {
        let mut canvas = Canvas::new(picture);
        let centre = |x: i32, y: i32| Point2::new(f64::from(x) + 0.5, f64::from(y) + 0.5);
        for (x0, y0, x1, y1) in points() {
            match name {
                "line_1px" => canvas.stroke(centre(x0, y0), centre(x1, y1), 1.0, COLOUR, 1.0),
                "disc_r3" => canvas.disc(centre(x0, y0), 3.0, COLOUR, 1.0),
                _ => canvas.shade(PixelRect::new(i64::from(x0), i64::from(y0), 20, 12), COLOUR, 1.0),
            }
        }
        canvas.into_picture()
    }

    pub fn theirs(name: &str, mut picture: RgbImage) -> RgbImage {
        for (x0, y0, x1, y1) in points() {
            match name {
                "line_1px" => {
                    draw_antialiased_line_segment_mut(&mut picture, (x0, y0), (x1, y1), COLOUR, interpolate)
                }
                "disc_r3" => draw_filled_circle_mut(&mut picture, (x0, y0), 3, COLOUR),
                _ => draw_filled_rect_mut(&mut picture, Rect::at(x0, y0).of_size(20, 12), COLOUR),
            }
        }
        picture
    }

    /// "identical", or how many pixels differ and by how much at most (one channel).
    pub fn difference(a: &RgbImage, b: &RgbImage) -> String {
        let mut count = 0;
        let mut max = 0;
        for (p, q) in a.pixels().zip(b.pixels()) {
            let d =
                p.0.iter()
                    .zip(q.0)
                    .map(|(&x, y)| x.abs_diff(y))
                    .max()
                    .unwrap_or(0);
            if d > 0 {
                count += 1;
                max = max.max(d);
            }
        }
        if count == 0 {
            "identical".to_string()
        } else {
            format!("{count} pixels differ, by up to {max}")
        }
    }
}

fn overlay_primitives(c: &mut Criterion) {
    let mut g = c.benchmark_group(overlay_bench::GROUP);
    g.sample_size(30)
        .measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(500));
    let background = overlay_bench::background();
    for &name in overlay_bench::PAIRS {
        g.bench_function(BenchmarkId::new("ours", name), |b| {
            b.iter(|| overlay_bench::ours(name, black_box(background.clone())))
        });
        g.bench_function(BenchmarkId::new("imageproc", name), |b| {
            b.iter(|| overlay_bench::theirs(name, black_box(background.clone())))
        });
    }
    g.finish();
}

fn overlay_primitives_table() {
    println!("\noverlay primitives on 640x480 (200 shapes), medians in ms; ratio = imageproc / ours");
    println!(
        "{:<12} {:>9} {:>10} {:>7}  result",
        "primitive", "ours", "imageproc", "ratio"
    );
    let background = overlay_bench::background();
    for &name in overlay_bench::PAIRS {
        let ours = median_ms(overlay_bench::GROUP, &format!("ours/{name}"));
        let theirs = median_ms(overlay_bench::GROUP, &format!("imageproc/{name}"));
        let cell = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.3}"));
        let ratio = match (theirs, ours) {
            (Some(t), Some(o)) if o > 0.0 => format!("{:.2}", t / o),
            _ => "-".into(),
        };
        let a = overlay_bench::ours(name, background.clone());
        let b = overlay_bench::theirs(name, background.clone());
        println!(
            "{:<12} {:>9} {:>10} {:>7}  {}",
            name,
            cell(ours),
            cell(theirs),
            ratio,
            overlay_bench::difference(&a, &b)
        );
    }
}
