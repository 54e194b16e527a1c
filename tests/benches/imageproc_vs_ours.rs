//! "imageproc vs ours": each hand-written image operation of the mask and contour stages against
//! imageproc's counterpart, on the same images in the same run, with whether the answers agree.
//!
//! Timing: the two sides of a row run interleaved, one batch (~[`BATCH_MS`]) of one then one of
//! the other, for [`rounds`] rounds, alternating which goes first; each side's figure is the
//! median batch's time per call, so a burst of load from other processes on the shared machine
//! hits both sides alike. With `IMAGEPROC_VS_OURS_INSTRUCTIONS=1` the bench also runs itself once
//! under `valgrind --tool=callgrind` (each call of a row between two dumps) and adds the
//! instruction counts per call, which do not depend on the load.
//!
//! Inputs: a tool-like scene drawn here (a wrench with a ring end, anti-aliased, sensor noise,
//! a few specks) at 640x480 and 1280x960, and the Middlebury Adirondack photo resized to the same
//! sizes when ../shared/data is present.

use graspd::contour::trace_outer_boundary;
use graspd::mask::blur::gaussian_blur;
use graspd::mask::canny::{canny_edges, dilate_square, step_edge_magnitude};
use graspd::mask::component::largest_component_filled;
use graspd::mask::otsu::otsu_level;
use graspd::mask::{MIN_CONTRAST_GREY, Mask, blur::gaussian_half_kernel, object_mask};
use graspd::params::PlanParams;
use image::GrayImage;
use image::imageops::FilterType;
use imageproc::contours::{BorderType, find_contours};
use imageproc::distance_transform::Norm;
use imageproc::region_labelling::{Connectivity, connected_components};
use std::collections::HashSet;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

/// Target length of one timed batch, ms.
const BATCH_MS: f64 = 15.0;
/// Environment variable: the child process that runs each call once under callgrind.
const CALLGRIND_CHILD: &str = "IMAGEPROC_VS_OURS_CALLGRIND_CHILD";

/// Rounds per row (`IMAGEPROC_VS_OURS_ROUNDS`, default 11).
fn rounds() -> usize {
    std::env::var("IMAGEPROC_VS_OURS_ROUNDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(11)
        .max(1)
}

pub struct Input {
    pub name: String,
    pub gray: GrayImage,
}

/// The scene drawn here at each size, and the photo when `photo` exists.
pub fn inputs(sizes: &[(u32, u32)], photo: &Path) -> Vec<Input> {
    let mut out = Vec::new();
    for &(w, h) in sizes {
        out.push(Input {
            name: format!("scene_{w}x{h}"),
            gray: wrench_scene(w, h),
        });
        if photo.exists() {
            let gray = image::imageops::resize(
                &image::open(photo).expect("photo decodes").to_luma8(),
                w,
                h,
                FilterType::Triangle,
            );
            out.push(Input {
                name: format!("photo_{w}x{h}"),
                gray,
            });
        }
    }
    out
}

/// A dark wrench (a bar ending in a ring, whose hole shows the background) on a light
/// background, with 4x4-supersampled anti-aliased edges, +-12 grey of deterministic noise and
/// five small specks, scaled to the canvas.
pub fn wrench_scene(width: u32, height: u32) -> GrayImage {
    let s = height as f64;
    let (ax, ay, bx, by) = (0.22 * width as f64, 0.68 * s, 0.62 * width as f64, 0.42 * s);
    let bar_radius = 0.05 * s;
    let (ring_x, ring_y, ring_outer, ring_inner) = (bx + 0.08 * s, by - 0.05 * s, 0.15 * s, 0.065 * s);
    let specks: Vec<(f64, f64, f64)> = (0..5)
        .map(|k| {
            let t = k as f64 / 5.0;
            (
                (0.1 + 0.8 * t) * width as f64,
                (0.12 + 0.05 * (k % 2) as f64) * s,
                (1.5 + k as f64) * s / 480.0,
            )
        })
        .collect();
    let inside = |x: f64, y: f64| {
        let (dx, dy) = (bx - ax, by - ay);
        let t = (((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
        let bar = (x - ax - t * dx).hypot(y - ay - t * dy) <= bar_radius;
        let r = (x - ring_x).hypot(y - ring_y);
        let ring = r <= ring_outer && r >= ring_inner;
        let speck = specks.iter().any(|&(cx, cy, rad)| (x - cx).hypot(y - cy) <= rad);
        (bar && (x - ring_x).hypot(y - ring_y) >= ring_inner) || ring || speck
    };
    GrayImage::from_fn(width, height, |x, y| {
        let mut covered = 0u32;
        for j in 0..4 {
            for i in 0..4 {
                let (sx, sy) = (
                    x as f64 + (i as f64 + 0.5) / 4.0,
                    y as f64 + (j as f64 + 0.5) / 4.0,
                );
                covered += u32::from(inside(sx, sy));
            }
        }
        let coverage = covered as f64 / 16.0;
        let clean = 205.0 - coverage * (205.0 - 55.0);
        // An integer hash of the pixel position: the same noise on every run.
        let mut n =
            (x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (y as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
        n ^= n >> 29;
        n = n.wrapping_mul(0xBF58_476D_1CE4_E5B9);
        n ^= n >> 32;
        let noise = (n % 25) as f64 - 12.0;
        image::Luma([(clean + noise).round().clamp(0.0, 255.0) as u8])
    })
}

/// One table row: an operation on one input, both sides timed, and how their answers compare.
pub struct Row {
    pub operation: &'static str,
    pub input: String,
    pub ours_ms: f64,
    pub imageproc_ms: f64,
    pub agreement: String,
    /// Instructions per call (ours, imageproc), when counted under callgrind.
    pub instructions: Option<(u64, u64)>,
}

fn batch<R>(f: &mut impl FnMut() -> R, n: usize) -> f64 {
    let start = Instant::now();
    for _ in 0..n {
        black_box(f());
    }
    start.elapsed().as_secs_f64() * 1e3 / n as f64
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Interleaved medians (ms per call) of `ours` and `theirs`; see the module doc.
fn time_pair<A, B>(mut ours: impl FnMut() -> A, mut theirs: impl FnMut() -> B) -> (f64, f64) {
    // The first call of each warms caches and allocator; it also sizes the batches.
    let n_ours = ((BATCH_MS / batch(&mut ours, 1).max(1e-6)).ceil() as usize).clamp(1, 100_000);
    let n_theirs = ((BATCH_MS / batch(&mut theirs, 1).max(1e-6)).ceil() as usize).clamp(1, 100_000);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for round in 0..rounds() {
        if round % 2 == 0 {
            a.push(batch(&mut ours, n_ours));
            b.push(batch(&mut theirs, n_theirs));
        } else {
            b.push(batch(&mut theirs, n_theirs));
            a.push(batch(&mut ours, n_ours));
        }
    }
    (median(a), median(b))
}

/// Marks around each counted call in the callgrind child, which dumps its counts on entering
/// either: the dump taken on entering the end mark holds exactly the call.
#[inline(never)]
fn imageproc_vs_ours_mark_start() {
    // Distinct bodies, so that the two marks are never merged into one function.
    black_box(1u8);
}

#[inline(never)]
fn imageproc_vs_ours_mark_end() {
    black_box(2u8);
}

fn counted<R>(f: &mut impl FnMut() -> R) {
    imageproc_vs_ours_mark_start();
    black_box(f());
    imageproc_vs_ours_mark_end();
}

/// Either times the pair or (in the callgrind child) runs each side once between dumps.
fn measure<A, B>(counting: bool, mut ours: impl FnMut() -> A, mut theirs: impl FnMut() -> B) -> (f64, f64) {
    if counting {
        // Warm-up outside the counted calls: lazy initialisation is not the operation's cost.
        black_box(ours());
        black_box(theirs());
        counted(&mut ours);
        counted(&mut theirs);
        (0.0, 0.0)
    } else {
        time_pair(ours, theirs)
    }
}

fn to_image(mask: &Mask) -> GrayImage {
    GrayImage::from_raw(
        mask.width(),
        mask.height(),
        mask.as_bytes()
            .iter()
            .map(|&v| if v != 0 { 255 } else { 0 })
            .collect(),
    )
    .expect("mask size")
}

/// How two u8 rasters of one size differ: "identical", or the count and largest difference.
fn compare_pixels(ours: &[u8], theirs: &[u8]) -> String {
    let differing = ours.iter().zip(theirs).filter(|(a, b)| a != b).count();
    if differing == 0 {
        return "identical".into();
    }
    let max = ours
        .iter()
        .zip(theirs)
        .map(|(&a, &b)| a.abs_diff(b))
        .max()
        .unwrap_or(0);
    let mean: f64 = ours
        .iter()
        .zip(theirs)
        .map(|(&a, &b)| b as f64 - a as f64)
        .sum::<f64>()
        / ours.len() as f64;
    format!(
        "{differing} px differ ({:.1} %), max diff {max}, mean imageproc - ours {mean:+.2}",
        100.0 * differing as f64 / ours.len() as f64
    )
}

/// The object pixels on the inner side of each crack of our outer boundary.
fn crack_boundary_pixels(mask: &Mask) -> HashSet<(i64, i64)> {
    let Some(contour) = trace_outer_boundary(mask) else {
        return HashSet::new();
    };
    let p = &contour.points;
    (0..p.len())
        .map(|k| {
            let (a, b) = (p[k], p[(k + 1) % p.len()]);
            let d = ((b.x - a.x) as i64, (b.y - a.y) as i64);
            // Inward normal of counter-clockwise-as-displayed travel in the y-down frame.
            let n = (d.1, -d.0);
            (
                a.x as i64 + (d.0 + n.0 - 1).div_euclid(2),
                a.y as i64 + (d.1 + n.1 - 1).div_euclid(2),
            )
        })
        .collect()
}

/// imageproc's largest 8-connected component with holes filled: label, count, keep the largest
/// (first label on a tie, as ours), then flood the 4-connected outside from a one-pixel frame.
fn imageproc_largest_filled(binary: &GrayImage) -> GrayImage {
    let labels = connected_components(binary, Connectivity::Eight, image::Luma([0u8]));
    let mut areas: Vec<u64> = Vec::new();
    for p in labels.pixels() {
        let l = p.0[0] as usize;
        if l > 0 {
            if areas.len() < l {
                areas.resize(l, 0);
            }
            areas[l - 1] += 1;
        }
    }
    let winner = (0..areas.len()).fold(0, |b, l| if areas[l] > areas[b] { l } else { b }) as u32 + 1;
    let (w, h) = binary.dimensions();
    let mut framed = GrayImage::new(w + 2, h + 2);
    for (x, y, p) in labels.enumerate_pixels() {
        if p.0[0] == winner {
            framed.put_pixel(x + 1, y + 1, image::Luma([255]));
        }
    }
    imageproc::drawing::flood_fill_mut(&mut framed, 0, 0, image::Luma([128]));
    GrayImage::from_fn(w, h, |x, y| {
        image::Luma([if framed.get_pixel(x + 1, y + 1).0[0] == 128 {
            0
        } else {
            255
        }])
    })
}

/// All rows for one input.
fn rows_for(input: &Input, counting: bool) -> Vec<Row> {
    let gray = &input.gray;
    let (w, h) = (gray.width() as usize, gray.height() as usize);
    let params = PlanParams::default();
    let sigma = params.blur_sigma;
    let mut rows = Vec::new();
    let mut row = |operation, (ours_ms, imageproc_ms), agreement: String| {
        rows.push(Row {
            operation,
            input: input.name.clone(),
            ours_ms,
            imageproc_ms,
            agreement,
            instructions: None,
        })
    };

    let ours_blur = gaussian_blur(gray, sigma);
    let their_blur = imageproc::filter::gaussian_blur_f32(gray, sigma as f32);
    row(
        "Gaussian blur (sigma 1.4)",
        measure(
            counting,
            || gaussian_blur(gray, sigma),
            || imageproc::filter::gaussian_blur_f32(gray, sigma as f32),
        ),
        compare_pixels(ours_blur.as_raw(), their_blur.as_raw()),
    );

    let blurred = &ours_blur;
    let ours_level = otsu_level(blurred);
    let their_level = imageproc::contrast::otsu_level(blurred);
    row(
        "Otsu level",
        measure(
            counting,
            || otsu_level(blurred),
            || imageproc::contrast::otsu_level(blurred),
        ),
        match ours_level {
            Some(l) if l == their_level => format!("identical (level {l})"),
            _ => format!("ours {ours_level:?}, imageproc {their_level}"),
        },
    );

    // imageproc's Canny blurs with sigma 1.4 itself and takes fixed thresholds: it gets the raw
    // image and the thresholds ours chose automatically, ours gets its own blur.
    let floor = step_edge_magnitude(&gaussian_half_kernel(sigma), MIN_CONTRAST_GREY);
    let edges = canny_edges(blurred, floor);
    let (low, high) = (edges.low_threshold as f32, edges.high_threshold as f32);
    let their_edges = imageproc::edges::canny(gray, low, high);
    let ours_edge_bytes: Vec<u8> = edges.edges.iter().map(|&v| v * 255).collect();
    let their_edge_px = their_edges.as_raw().iter().filter(|&&v| v != 0).count();
    row(
        "Canny (blur + edges)",
        measure(
            counting,
            || canny_edges(&gaussian_blur(gray, sigma), floor),
            || imageproc::edges::canny(gray, low, high),
        ),
        format!(
            "thresholds {low}/{high}: ours {} edge px, imageproc {their_edge_px}; {}",
            edges.edge_px,
            compare_pixels(&ours_edge_bytes, their_edges.as_raw())
        ),
    );

    let ours_band = dilate_square(&edges.edges, w, h, 1, |v| v != 0);
    let edge_image = GrayImage::from_raw(w as u32, h as u32, ours_edge_bytes.clone()).expect("size");
    let their_band = imageproc::morphology::dilate(&edge_image, Norm::LInf, 1);
    let ours_band_bytes: Vec<u8> = ours_band.iter().map(|&v| v * 255).collect();
    row(
        "dilate 3x3 (Canny band)",
        measure(
            counting,
            || dilate_square(&edges.edges, w, h, 1, |v| v != 0),
            || imageproc::morphology::dilate(&edge_image, Norm::LInf, 1),
        ),
        compare_pixels(&ours_band_bytes, their_band.as_raw()),
    );

    // The mask stage's binary image: the blurred grey at or below the Otsu level.
    let level = ours_level.unwrap_or(127);
    let binary = Mask::from_fn(w as u32, h as u32, |x, y| blurred.get_pixel(x, y).0[0] <= level);
    let binary_image = to_image(&binary);
    let labels = connected_components(&binary_image, Connectivity::Eight, image::Luma([0u8]));
    let components = labels.pixels().map(|p| p.0[0]).max().unwrap_or(0);
    let ours_object = largest_component_filled(binary.clone()).expect("an object");
    let their_object = imageproc_largest_filled(&binary_image);
    row(
        "largest 8-component, holes filled",
        measure(
            counting,
            || largest_component_filled(binary.clone()),
            || imageproc_largest_filled(&binary_image),
        ),
        format!(
            "{components} components; {}",
            compare_pixels(to_image(&ours_object.mask).as_raw(), their_object.as_raw())
        ),
    );

    let object = object_mask(gray, None, &params)
        .expect("masks")
        .object
        .expect("an object");
    let object_image = to_image(&object);
    let ours_contour = trace_outer_boundary(&object).expect("a contour");
    let their_contours = find_contours::<i32>(&object_image);
    let outer = their_contours
        .iter()
        .find(|c| c.border_type == BorderType::Outer && c.parent.is_none());
    let their_pixels: HashSet<(i64, i64)> = outer
        .map(|c| c.points.iter().map(|p| (p.x as i64, p.y as i64)).collect())
        .unwrap_or_default();
    let ours_pixels = crack_boundary_pixels(&object);
    let only_ours = ours_pixels.difference(&their_pixels).count();
    let only_theirs = their_pixels.difference(&ours_pixels).count();
    row(
        "outer contour",
        measure(
            counting,
            || trace_outer_boundary(&object),
            || find_contours::<i32>(&object_image),
        ),
        format!(
            "other convention: ours {} pixel corners (cracks), imageproc {} pixel centres ({} \
             borders found); border pixels {}",
            ours_contour.len(),
            outer.map_or(0, |c| c.points.len()),
            their_contours.len(),
            if only_ours + only_theirs == 0 {
                "the same".to_string()
            } else {
                format!("differ ({only_ours} only ours, {only_theirs} only imageproc)")
            }
        ),
    );
    rows
}

/// Instruction counts per call from the callgrind child's dumps, in call order; `None` when
/// valgrind is missing or fails.
fn callgrind_counts() -> Option<Vec<u64>> {
    let exe = std::env::current_exe().ok()?;
    let dir = std::env::temp_dir().join(format!("imageproc_vs_ours_{}", std::process::id()));
    std::fs::create_dir_all(&dir).ok()?;
    let status = std::process::Command::new("valgrind")
        .args([
            "--tool=callgrind",
            "--dump-before=*imageproc_vs_ours_mark_start*",
            "--dump-before=*imageproc_vs_ours_mark_end*",
        ])
        .arg(format!("--callgrind-out-file={}", dir.join("cg.out").display()))
        .arg(&exe)
        .env(CALLGRIND_CHILD, "1")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .ok()?;
    let mut dumps: Vec<(usize, u64)> = Vec::new();
    for entry in std::fs::read_dir(&dir).ok()?.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(n) = name.strip_prefix("cg.out.").and_then(|n| n.parse::<usize>().ok()) else {
            continue;
        };
        let text = std::fs::read_to_string(entry.path()).ok()?;
        let trigger = text
            .lines()
            .find_map(|l| l.strip_prefix("desc: Trigger: "))
            .unwrap_or("");
        let total = text
            .lines()
            .find_map(|l| l.strip_prefix("summary: ").or_else(|| l.strip_prefix("totals: ")))
            .and_then(|v| v.split_whitespace().next()?.parse().ok())
            .unwrap_or(0);
        if !trigger.contains("imageproc_vs_ours_mark_end") {
            continue;
        }
        dumps.push((n, total));
    }
    let _ = std::fs::remove_dir_all(&dir);
    if !status.success() || dumps.is_empty() {
        return None;
    }
    dumps.sort();
    Some(dumps.into_iter().map(|(_, t)| t).collect())
}

/// Whether this process is the callgrind child (then it runs the group once and exits).
pub fn is_callgrind_child() -> bool {
    std::env::var_os(CALLGRIND_CHILD).is_some()
}

/// Runs the group on `inputs` (the counted pass only, in the callgrind child) and returns its
/// rows, with instruction counts when `IMAGEPROC_VS_OURS_INSTRUCTIONS=1`.
pub fn run(inputs: &[Input]) -> Vec<Row> {
    let counting = is_callgrind_child();
    let mut rows: Vec<Row> = inputs.iter().flat_map(|i| rows_for(i, counting)).collect();
    if !counting && std::env::var("IMAGEPROC_VS_OURS_INSTRUCTIONS").is_ok_and(|v| v == "1") {
        match callgrind_counts() {
            Some(counts) if counts.len() == 2 * rows.len() => {
                for (row, pair) in rows.iter_mut().zip(counts.chunks(2)) {
                    row.instructions = Some((pair[0], pair[1]));
                }
            }
            other => eprintln!(
                "imageproc vs ours: no instruction counts ({} dumps for {} rows; is valgrind installed?)",
                other.map_or(0, |c| c.len()),
                rows.len()
            ),
        }
    }
    rows
}

/// The table (markdown, as BENCHMARKS.md holds it).
pub fn print(rows: &[Row]) {
    println!(
        "\nimageproc vs ours: medians of {} interleaved rounds, ms per call; ratio = imageproc / ours",
        rounds()
    );
    println!(
        "| operation | input | ours | imageproc | ratio | instructions ours | imageproc | ratio | result |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        let (io, it, ir) = match r.instructions {
            Some((a, b)) => (
                format!("{:.2} M", a as f64 / 1e6),
                format!("{:.2} M", b as f64 / 1e6),
                format!("{:.2}", b as f64 / a.max(1) as f64),
            ),
            None => ("-".into(), "-".into(), "-".into()),
        };
        println!(
            "| {} | {} | {:.3} | {:.3} | {:.2} | {io} | {it} | {ir} | {} |",
            r.operation,
            r.input,
            r.ours_ms,
            r.imageproc_ms,
            r.imageproc_ms / r.ours_ms,
            r.agreement
        );
    }
}
