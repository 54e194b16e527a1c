//! Scene accuracy: the objects a segmenter returns against the labelled instances of a scene, by the
//! intersection over union (IoU) of their pixel masks, with a one-to-one greedy matching at
//! IoU >= 0.5; and the baseline segmenter the pipeline is compared with.
//!
//! A returned polygon covers the pixels whose centres (i + 0.5, j + 0.5) lie inside it (even-odd
//! rule, docs/api.md's pixel convention). IoU(A, L) = |A n L| / (|A| + |L| - |A n L|). Matching
//! takes the pairs with IoU of at least 0.5 best first, each object and each label at most once.
//! Precision = matched / returned (not counted on scenes named `_partial`, which label only some
//! objects), recall = matched / labelled, mean IoU over the matches. A grasp is on an object when its three contacts all lie
//! within `ON_OUTLINE_PX` of the outline (the label's pixels with a 4-neighbour of another label)
//! of one and the same label (`best`: the outline's accuracy too); a second share (`obj`) asks
//! only whether the grasp's object is matched to a label, on the scenes that count precision
//! (whether the best grasp went to a real object rather than a false one, however far a
//! misregistered label lies from the visible border).
//!
//! The baseline is what twenty lines of OpenCV do: the background as a per-channel median filter
//! over a window of a quarter of the image's short side (computed at quarter resolution, then
//! scaled back up), the colour difference's magnitude thresholded by Otsu, a 3 x 3 opening, the
//! 8-connected components touching the border dropped and those of at least the minimum area kept
//! as objects (holes are not filled).
//!
//! Included with `#[path]` by `tests/pipeline/main.rs` (for `scene` and `scene_accuracy`) and
//! `tests/benches/scenes.rs`.

use graspd::cancel::Cancel;
use graspd::decode::DecodeLimits;
use graspd::geometry::camera::Pinhole;
use graspd::params::PlanParams;
use graspd::pipeline::{PlanBytes, RgbdBytes, plan_bytes_cancellable, plan_rgbd_cancellable};
use graspd::scene::depth::DepthSettings;
use image::imageops::{self, FilterType};
use image::{DynamicImage, GrayImage, Luma, RgbImage};
use imageproc::distance_transform::Norm;
use imageproc::region_labelling::{Connectivity, connected_components};
use std::path::{Path, PathBuf};

/// Minimum IoU for a returned object to count as finding a labelled one.
pub const MATCH_IOU: f64 = 0.5;

/// How far a contact may lie from a label's outline pixels and still be on that object, px.
pub const ON_OUTLINE_PX: f64 = 4.0;

/// A scene folder: `rgb.png`, `labels.png` and, for a fixed cell, `background.png`.
#[derive(Clone, Debug)]
pub struct SceneFolder {
    pub name: String,
    pub dir: PathBuf,
    /// Only some objects are labelled: precision is not counted.
    pub partial: bool,
}

impl SceneFolder {
    pub fn rgb_path(&self) -> PathBuf {
        self.dir.join("rgb.png")
    }

    pub fn background_path(&self) -> Option<PathBuf> {
        let path = self.dir.join("background.png");
        path.exists().then_some(path)
    }
}

/// The scene folders under `root` (those holding both `rgb.png` and `labels.png`), by name.
pub fn scene_folders(root: &Path) -> Vec<SceneFolder> {
    let entries = std::fs::read_dir(root).unwrap_or_else(|e| panic!("{}: {e}", root.display()));
    let mut folders: Vec<SceneFolder> = entries
        .filter_map(|entry| {
            let dir = entry.ok()?.path();
            let has = |file: &str| dir.join(file).is_file();
            if !(has("rgb.png") && has("labels.png")) {
                return None;
            }
            let name = dir.file_name()?.to_string_lossy().into_owned();
            Some(SceneFolder {
                partial: name.ends_with("_partial"),
                name,
                dir,
            })
        })
        .collect();
    folders.sort_by(|a, b| a.name.cmp(&b.name));
    folders
}

/// A label image: 0 = background, 1..=max = instances.
pub struct Labels {
    pub width: u32,
    pub height: u32,
    /// Row-major, one value per pixel.
    pub values: Vec<u16>,
    /// Pixel count of each label value (index 0 = background).
    pub areas: Vec<usize>,
}

impl Labels {
    /// Reads an 8- or 16-bit grey label image (values kept as they are, not rescaled).
    pub fn read(path: &Path) -> Labels {
        let image = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let (width, height) = (image.width(), image.height());
        match image {
            DynamicImage::ImageLuma8(gray) => Labels::from_gray(&gray),
            DynamicImage::ImageLuma16(gray) => Labels::from_values(width, height, gray.into_raw()),
            other => panic!(
                "{}: labels must be 8- or 16-bit grey, not {:?}",
                path.display(),
                other.color()
            ),
        }
    }

    /// An 8-bit label image in memory (a renderer's).
    pub fn from_gray(labels: &GrayImage) -> Labels {
        let values = labels.as_raw().iter().map(|&v| u16::from(v)).collect();
        Labels::from_values(labels.width(), labels.height(), values)
    }

    /// A label image from its row-major values.
    pub fn from_values(width: u32, height: u32, values: Vec<u16>) -> Labels {
        assert_eq!(values.len(), (width * height) as usize, "one value per pixel");
        let max = values.iter().copied().max().unwrap_or(0);
        let mut areas = vec![0; usize::from(max) + 1];
        for &v in &values {
            areas[usize::from(v)] += 1;
        }
        Labels {
            width,
            height,
            values,
            areas,
        }
    }

    /// How many instances are labelled (label values with at least one pixel).
    pub fn instances(&self) -> usize {
        self.areas.iter().skip(1).filter(|&&a| a > 0).count()
    }

    /// Each label's outline: the centres of its pixels that have a 4-neighbour of another value
    /// (or lie on the image's edge), indexed by label value.
    pub fn outlines(&self) -> Vec<Vec<[f64; 2]>> {
        let (w, h) = (self.width as usize, self.height as usize);
        let mut outlines = vec![Vec::new(); self.areas.len()];
        for y in 0..h {
            for x in 0..w {
                let v = self.values[y * w + x];
                if v == 0 {
                    continue;
                }
                let differs = |nx: usize, ny: usize| self.values[ny * w + nx] != v;
                let edge = x == 0 || y == 0 || x + 1 == w || y + 1 == h;
                if edge || differs(x - 1, y) || differs(x + 1, y) || differs(x, y - 1) || differs(x, y + 1) {
                    outlines[usize::from(v)].push([x as f64 + 0.5, y as f64 + 0.5]);
                }
            }
        }
        outlines
    }
}

/// The pixels (row-major indices) whose centres lie inside the polygon (even-odd rule), by scanlines.
pub fn rasterise_polygon(vertices: &[[f64; 2]], width: u32, height: u32) -> Vec<u32> {
    let n = vertices.len();
    let mut pixels = Vec::new();
    if n < 3 {
        return pixels;
    }
    let (y_min, y_max) = vertices
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v[1]), hi.max(v[1]))
        });
    // Rows whose centre j + 0.5 lies in [y_min, y_max].
    let first_row = (y_min - 0.5).ceil().max(0.0) as i64;
    let last_row = (y_max - 0.5).floor().min(f64::from(height) - 1.0) as i64;
    let mut crossings = Vec::new();
    for row in first_row..=last_row {
        let row = row as u32;
        let yc = f64::from(row) + 0.5;
        crossings.clear();
        for i in 0..n {
            let [x0, y0] = vertices[i];
            let [x1, y1] = vertices[(i + 1) % n];
            // Half-open in y so that a vertex on the scanline is counted once.
            if (y0 <= yc) != (y1 <= yc) {
                crossings.push(x0 + (yc - y0) * (x1 - x0) / (y1 - y0));
            }
        }
        crossings.sort_by(f64::total_cmp);
        for pair in crossings.chunks_exact(2) {
            // Columns whose centre i + 0.5 lies in [pair[0], pair[1]).
            let from = (pair[0] - 0.5).ceil().max(0.0) as u32;
            let to = (pair[1] - 0.5).ceil().min(f64::from(width)).max(0.0) as u32;
            pixels.extend((from..to).map(|column| row * width + column));
        }
    }
    pixels
}

/// One matched pair: returned object index, label value, IoU.
#[derive(Clone, Copy, Debug)]
pub struct Match {
    pub object: usize,
    pub label: u16,
    pub iou: f64,
}

/// The greedy one-to-one matching at IoU >= [`MATCH_IOU`], best IoU first (ties by object index,
/// then label value).
pub fn match_objects(objects: &[Vec<u32>], labels: &Labels) -> Vec<Match> {
    let mut candidates = Vec::new();
    let mut overlap = vec![0usize; labels.areas.len()];
    for (object, pixels) in objects.iter().enumerate() {
        overlap.iter_mut().for_each(|c| *c = 0);
        for &p in pixels {
            overlap[usize::from(labels.values[p as usize])] += 1;
        }
        for (label, &inter) in overlap.iter().enumerate().skip(1) {
            if inter == 0 {
                continue;
            }
            let union = pixels.len() + labels.areas[label] - inter;
            let iou = inter as f64 / union as f64;
            if iou >= MATCH_IOU {
                candidates.push(Match {
                    object,
                    label: label as u16,
                    iou,
                });
            }
        }
    }
    candidates.sort_by(|a, b| {
        b.iou
            .total_cmp(&a.iou)
            .then(a.object.cmp(&b.object))
            .then(a.label.cmp(&b.label))
    });
    let mut object_used = vec![false; objects.len()];
    let mut label_used = vec![false; labels.areas.len()];
    let mut matches = Vec::new();
    for m in candidates {
        if !object_used[m.object] && !label_used[usize::from(m.label)] {
            object_used[m.object] = true;
            label_used[usize::from(m.label)] = true;
            matches.push(m);
        }
    }
    matches
}

/// Whether the contacts all lie within [`ON_OUTLINE_PX`] of one label's outline.
pub fn grasp_on_one_object(contacts: &[[f64; 2]], outlines: &[Vec<[f64; 2]>]) -> bool {
    let limit = ON_OUTLINE_PX * ON_OUTLINE_PX;
    let near = |outline: &[[f64; 2]], c: &[f64; 2]| {
        outline
            .iter()
            .any(|o| (o[0] - c[0]) * (o[0] - c[0]) + (o[1] - c[1]) * (o[1] - c[1]) <= limit)
    };
    outlines
        .iter()
        .skip(1)
        .any(|outline| contacts.iter().all(|c| near(outline, c)))
}

/// One segmenter's result on one scene.
#[derive(Clone, Copy, Debug, Default)]
pub struct SceneScore {
    pub returned: usize,
    pub labelled: usize,
    pub matched: usize,
    pub iou_sum: f64,
    /// Scene-level best grasps, and those on one labelled object (0 and 0 for the baseline).
    pub best_grasps: usize,
    pub best_on_object: usize,
    /// Best grasps on an object matched to a label, of those judged (none on a `_partial` scene,
    /// whose unlabelled objects may be real).
    pub best_judged: usize,
    pub best_on_matched: usize,
    pub partial: bool,
}

impl SceneScore {
    /// Scores returned masks and best grasps against the labels.
    pub fn new(objects: &[Vec<u32>], best: &[BestGrasp], labels: &Labels, partial: bool) -> Self {
        let matches = match_objects(objects, labels);
        let outlines = if best.is_empty() {
            Vec::new()
        } else {
            labels.outlines()
        };
        SceneScore {
            returned: objects.len(),
            labelled: labels.instances(),
            matched: matches.len(),
            iou_sum: matches.iter().map(|m| m.iou).sum(),
            best_grasps: best.len(),
            best_on_object: best
                .iter()
                .filter(|g| grasp_on_one_object(&g.contacts, &outlines))
                .count(),
            best_judged: if partial { 0 } else { best.len() },
            best_on_matched: if partial {
                0
            } else {
                best.iter()
                    .filter(|g| matches.iter().any(|m| m.object == g.object))
                    .count()
            },
            partial,
        }
    }

    /// Matched / returned; `None` on a `_partial` scene (unlabelled objects are not false positives)
    /// and when nothing was returned.
    pub fn precision(&self) -> Option<f64> {
        (!self.partial && self.returned > 0).then(|| self.matched as f64 / self.returned as f64)
    }

    pub fn recall(&self) -> f64 {
        if self.labelled == 0 {
            1.0
        } else {
            self.matched as f64 / self.labelled as f64
        }
    }

    pub fn mean_iou(&self) -> Option<f64> {
        (self.matched > 0).then(|| self.iou_sum / self.matched as f64)
    }

    pub fn best_share(&self) -> Option<f64> {
        (self.best_grasps > 0).then(|| self.best_on_object as f64 / self.best_grasps as f64)
    }

    pub fn matched_best_share(&self) -> Option<f64> {
        (self.best_judged > 0).then(|| self.best_on_matched as f64 / self.best_judged as f64)
    }
}

/// Scores summed over scenes (pooled counts, not a mean of ratios).
#[derive(Clone, Copy, Debug, Default)]
pub struct Totals {
    /// Over the scenes that count precision.
    pub returned: usize,
    pub matched_counted: usize,
    pub labelled: usize,
    pub matched: usize,
    pub iou_sum: f64,
    pub best_grasps: usize,
    pub best_on_object: usize,
    pub best_judged: usize,
    pub best_on_matched: usize,
}

impl Totals {
    pub fn add(&mut self, s: &SceneScore) {
        if !s.partial {
            self.returned += s.returned;
            self.matched_counted += s.matched;
        }
        self.labelled += s.labelled;
        self.matched += s.matched;
        self.iou_sum += s.iou_sum;
        self.best_grasps += s.best_grasps;
        self.best_on_object += s.best_on_object;
        self.best_judged += s.best_judged;
        self.best_on_matched += s.best_on_matched;
    }

    pub fn precision(&self) -> f64 {
        if self.returned == 0 {
            0.0
        } else {
            self.matched_counted as f64 / self.returned as f64
        }
    }

    pub fn recall(&self) -> f64 {
        if self.labelled == 0 {
            0.0
        } else {
            self.matched as f64 / self.labelled as f64
        }
    }

    /// The harmonic mean of the pooled precision and recall (0 when both are 0).
    pub fn f1(&self) -> f64 {
        let (p, r) = (self.precision(), self.recall());
        if p + r == 0.0 { 0.0 } else { 2.0 * p * r / (p + r) }
    }

    pub fn mean_iou(&self) -> Option<f64> {
        (self.matched > 0).then(|| self.iou_sum / self.matched as f64)
    }

    pub fn best_share(&self) -> Option<f64> {
        (self.best_grasps > 0).then(|| self.best_on_object as f64 / self.best_grasps as f64)
    }

    pub fn matched_best_share(&self) -> Option<f64> {
        (self.best_judged > 0).then(|| self.best_on_matched as f64 / self.best_judged as f64)
    }
}

/// `value` with two decimals, or `-` when there is none.
pub fn cell(value: Option<f64>) -> String {
    value.map_or_else(|| "-".to_string(), |v| format!("{v:.2}"))
}

/// One row of the side-by-side table: scene, then P, R, mean IoU, the best grasps' shares (`best`:
/// every contact on one label's outline; `obj`: on an object matched to a label) for ours, then
/// P, R, mean IoU for the baseline.
pub fn table_row(name: &str, ours: &SceneScore, base: &SceneScore) -> String {
    format!(
        "{name:<36} {:>3}/{:<3} {:>5} {:>5} {:>5} {:>5} {:>5} | {:>3} {:>5} {:>5} {:>5}",
        ours.matched,
        ours.labelled,
        cell(ours.precision()),
        cell(Some(ours.recall())),
        cell(ours.mean_iou()),
        cell(ours.best_share()),
        cell(ours.matched_best_share()),
        base.returned,
        cell(base.precision()),
        cell(Some(base.recall())),
        cell(base.mean_iou()),
    )
}

pub fn table_header() -> String {
    format!(
        "{:<36} {:>7} {:>5} {:>5} {:>5} {:>5} {:>5} | {:>3} {:>5} {:>5} {:>5}",
        "scene", "ours m/l", "P", "R", "IoU", "best", "obj", "n", "P", "R", "IoU"
    )
}

pub fn totals_row(name: &str, ours: &Totals, base: &Totals) -> String {
    format!(
        "{name:<36} {:>3}/{:<3} {:>5} {:>5} {:>5} {:>5} {:>5} | {:>3} {:>5} {:>5} {:>5}   F1 ours {:.2} baseline {:.2}",
        ours.matched,
        ours.labelled,
        cell(Some(ours.precision())),
        cell(Some(ours.recall())),
        cell(ours.mean_iou()),
        cell(ours.best_share()),
        cell(ours.matched_best_share()),
        base.returned,
        cell(Some(base.precision())),
        cell(Some(base.recall())),
        cell(base.mean_iou()),
        ours.f1(),
        base.f1(),
    )
}

/// A scene-level best grasp: its object's index in [`Ours::objects`], and its contacts.
pub struct BestGrasp {
    pub object: usize,
    pub contacts: Vec<[f64; 2]>,
}

/// What the pipeline returned on a scene.
pub struct Ours {
    /// Each returned object's polygon (`contour.vertices`), rasterised.
    pub objects: Vec<Vec<u32>>,
    /// The scene-level best grasps.
    pub best: Vec<BestGrasp>,
    /// The scene step's time (the database's `timings_ms.mask`), ms.
    pub scene_ms: f64,
}

/// Plans a scene's `rgb.png` through the library's entry point (decode included), with its
/// `background.png` when `with_background` and the folder has one.
pub fn plan_scene_folder(folder: &SceneFolder, params: &PlanParams, with_background: bool) -> Ours {
    let read = |path: &Path| std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let image = read(&folder.rgb_path());
    let background = folder
        .background_path()
        .filter(|_| with_background)
        .map(|p| read(&p));
    let parts = PlanBytes {
        image: &image,
        mask: None,
        background: background.as_deref(),
    };
    let database = plan_bytes_cancellable(parts, params, &DecodeLimits::default(), &Cancel::default())
        .unwrap_or_else(|e| panic!("{}: {e}", folder.name))
        .expect("a flag nobody raises never cancels")
        .database;
    ours_of(&database)
}

/// Each object's polygon rasterised, and the scene-level best grasps' contacts.
pub fn ours_of(database: &graspd::database::GraspDatabase) -> Ours {
    let (w, h) = (database.image.width, database.image.height);
    let objects = database
        .objects
        .iter()
        .map(|o| {
            let vertices: Vec<[f64; 2]> = o.contour.vertices.iter().map(|v| [v.x, v.y]).collect();
            rasterise_polygon(&vertices, w, h)
        })
        .collect();
    let best = database
        .best
        .iter()
        .map(|g| BestGrasp {
            object: database
                .objects
                .iter()
                .position(|o| o.id == g.object)
                .expect("a best grasp's object is planned"),
            contacts: g.grasp.contacts.iter().map(|c| [c.point.x, c.point.y]).collect(),
        })
        .collect();
    Ours {
        objects,
        best,
        scene_ms: database.timings_ms.mask,
    }
}

/// A folder's camera (`camera.json`: fx, fy, cx, cy and notes), `None` without one.
pub fn folder_camera(folder: &SceneFolder) -> Option<Pinhole> {
    let text = std::fs::read_to_string(folder.dir.join("camera.json")).ok()?;
    let json: serde_json::Value =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", folder.name));
    Some(Pinhole::from_json(&json).unwrap_or_else(|e| panic!("{}: {e}", folder.name)))
}

/// Plans a folder's `rgb.png` with its `depth.png` (millimetres) and camera through the library's
/// RGB-D entry point.
pub fn plan_rgbd_folder(folder: &SceneFolder, camera: Pinhole, params: &PlanParams) -> Ours {
    let read = |path: &Path| std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let color = read(&folder.rgb_path());
    let depth = read(&folder.dir.join("depth.png"));
    ours_of(&plan_rgbd_bytes(&folder.name, &color, &depth, camera, params))
}

/// Plans encoded colour and 16-bit depth (millimetres) with the defaults of the depth parameters
/// through the library's RGB-D entry point; `name` says which frame failed.
pub fn plan_rgbd_bytes(
    name: &str,
    color: &[u8],
    depth: &[u8],
    camera: Pinhole,
    params: &PlanParams,
) -> graspd::database::GraspDatabase {
    let parts = RgbdBytes {
        color,
        depth,
        depth_scale_m: 0.001,
        camera,
        settings: DepthSettings::default(),
        finger_radius_m: None,
        max_opening_m: None,
        background: None,
    };
    plan_rgbd_cancellable(parts, params, &DecodeLimits::default(), &Cancel::default())
        .unwrap_or_else(|e| panic!("{name}: {e}"))
        .expect("a flag nobody raises never cancels")
        .database
}

/// One RGB-D folder scored: ours through [`plan_rgbd_folder`] and the depth baseline with the same
/// smallest object, both against `labels.png`; and our scene step's time, ms.
pub fn score_rgbd_folder(
    folder: &SceneFolder,
    camera: Pinhole,
    params: &PlanParams,
) -> (SceneScore, SceneScore, f64) {
    let labels = Labels::read(&folder.dir.join("labels.png"));
    let planned = plan_rgbd_folder(folder, camera, params);
    let ours = SceneScore::new(&planned.objects, &planned.best, &labels, folder.partial);
    let depth = image::open(folder.dir.join("depth.png"))
        .unwrap_or_else(|e| panic!("{}: {e}", folder.name))
        .to_luma16();
    let min_area_px = params.min_area_in(depth.width(), depth.height(), false) as usize;
    let base = SceneScore::new(
        &depth_baseline_objects(&depth, &camera, min_area_px),
        &[],
        &labels,
        folder.partial,
    );
    (ours, base, planned.scene_ms)
}

/// The depth baseline (what thirty lines of numpy do): the support plane by RANSAC (the library's
/// fit, 1 cm band), pixels more than 12 mm above it, pixels whose depth differs from a
/// 4-neighbour's by more than 2 cm cut out, 8-connected components of at least `min_area_px`.
pub fn depth_baseline_objects(
    depth: &image::ImageBuffer<Luma<u16>, Vec<u16>>,
    camera: &Pinhole,
    min_area_px: usize,
) -> Vec<Vec<u32>> {
    let (w, h) = depth.dimensions();
    let z = |x: u32, y: u32| f64::from(depth.get_pixel(x, y)[0]) * 0.001;
    let point = |x: u32, y: u32| camera.point_at_depth(f64::from(x) + 0.5, f64::from(y) + 0.5, z(x, y));
    let samples: Vec<_> = (0..h)
        .step_by(4)
        .flat_map(|y| (0..w).step_by(4).map(move |x| (x, y)))
        .filter(|&(x, y)| z(x, y) > 0.0)
        .map(|(x, y)| point(x, y))
        .collect();
    let Some(plane) = graspd::geometry::plane::fit_plane(&samples, 0.01, 200) else {
        return Vec::new();
    };
    let above = GrayImage::from_fn(w, h, |x, y| {
        let zi = z(x, y);
        let edge = [
            (x.wrapping_sub(1), y),
            (x + 1, y),
            (x, y.wrapping_sub(1)),
            (x, y + 1),
        ]
        .into_iter()
        .filter(|&(nx, ny)| nx < w && ny < h)
        .any(|(nx, ny)| z(nx, ny) > 0.0 && (z(nx, ny) - zi).abs() > 0.02);
        Luma([255 * u8::from(zi > 0.0 && !edge && plane.height_m(&point(x, y)) > 0.012)])
    });
    let components = connected_components(&above, Connectivity::Eight, Luma([0u8]));
    let count = components.pixels().map(|p| p[0]).max().unwrap_or(0) as usize;
    let mut pixels = vec![Vec::new(); count + 1];
    for (x, y, p) in components.enumerate_pixels() {
        pixels[p[0] as usize].push(y * w + x);
    }
    let mut objects: Vec<Vec<u32>> = pixels
        .into_iter()
        .skip(1)
        .filter(|p| p.len() >= min_area_px)
        .collect();
    objects.sort_by_key(|p| std::cmp::Reverse(p.len()));
    objects
}

/// The baseline's objects (see the module doc), as pixel lists, largest first.
pub fn baseline_objects(rgb: &RgbImage, min_area_px: usize) -> Vec<Vec<u32>> {
    let (w, h) = rgb.dimensions();
    // Background: a median over a window of a quarter of the short side, at quarter resolution.
    let small = imageops::resize(rgb, (w / 4).max(1), (h / 4).max(1), FilterType::Triangle);
    let radius = (w.min(h) / 4 / 4 / 2).max(1);
    let background = imageops::resize(
        &imageproc::filter::median_filter(&small, radius, radius),
        w,
        h,
        FilterType::Triangle,
    );
    let difference = GrayImage::from_fn(w, h, |x, y| {
        let (a, b) = (rgb.get_pixel(x, y).0, background.get_pixel(x, y).0);
        let squares: f64 = (0..3).map(|k| (f64::from(a[k]) - f64::from(b[k])).powi(2)).sum();
        Luma([squares.sqrt().min(255.0) as u8])
    });
    let level = imageproc::contrast::otsu_level(&difference);
    let above = GrayImage::from_fn(w, h, |x, y| {
        Luma([255 * u8::from(difference.get_pixel(x, y)[0] > level)])
    });
    // A 3 x 3 opening removes isolated speckle, as the OpenCV recipes do.
    let mask = imageproc::morphology::open(&above, Norm::LInf, 1);
    let components = connected_components(&mask, Connectivity::Eight, Luma([0u8]));
    let count = components.pixels().map(|p| p[0]).max().unwrap_or(0) as usize;
    let mut pixels = vec![Vec::new(); count + 1];
    let mut on_border = vec![false; count + 1];
    for (x, y, p) in components.enumerate_pixels() {
        let c = p[0] as usize;
        pixels[c].push(y * w + x);
        on_border[c] |= x == 0 || y == 0 || x + 1 == w || y + 1 == h;
    }
    let mut objects: Vec<Vec<u32>> = pixels
        .into_iter()
        .enumerate()
        .skip(1)
        .filter(|(c, p)| !on_border[*c] && p.len() >= min_area_px)
        .map(|(_, p)| p)
        .collect();
    objects.sort_by_key(|p| std::cmp::Reverse(p.len()));
    objects
}
