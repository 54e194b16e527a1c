//! The overlay picture: the input image, dimmed, with the grasp database of every object drawn on
//! it and its legend beside it, as PNG.
//!
//! The grey input is mapped linearly from [0, 255] to [40, 180] so that the colours of the plan stand
//! out on any part of it. The [`layers`] are drawn on top in order, each for every object (contour,
//! object ids, grasping regions, excluded segments, vertices, centre of mass, segment numbers, then
//! the grasps of [`grasp_layers`]: each object's own best when none of the scene's best is on it,
//! unnumbered, then the scene's best numbered by rank, the top one highlighted), each in a colour of
//! the colour-blind-safe Okabe-Ito [`palette`], with numbers placed by [`labels`] off the labels
//! already drawn and off the other objects' boxes; the [`legend`] lists the layers that drew
//! something, with the counts (the number of objects, then sums over the objects), in a panel to
//! the right of the image, so that it hides nothing. All geometry is in the image frame of
//! [`crate::geometry`], so a vertex at the pixel corner (x, y) is drawn centred on that corner. The
//! primitives are in [`canvas`], the text in [`text`]; [`disparity`] draws a disparity map in false
//! colour.

pub mod canvas;
pub mod disparity;
pub mod grasp_layers;
pub mod labels;
pub mod layers;
pub mod legend;
pub mod palette;
pub mod text;

use crate::database::{GraspDatabase, SceneObject};
use crate::grasps::Grasp;
use canvas::Canvas;
use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, GrayImage, ImageEncoder, Rgb, RgbImage};

/// Darkest and brightest grey of the dimmed input.
const DIM_BLACK: u32 = 40;
const DIM_WHITE: u32 = 180;

/// The dimmed grey of an input value: 40 + g (180 - 40) / 255, rounded.
pub fn dimmed(g: u8) -> Rgb<u8> {
    let v = DIM_BLACK + (u32::from(g) * (DIM_WHITE - DIM_BLACK) + 127) / 255;
    let v = v.min(255) as u8;
    Rgb([v, v, v])
}

/// The overlay of `db` on `gray`: the plan drawn on the dimmed image, which keeps its size and
/// position (image pixel (x, y) is picture pixel (x, y)), and the legend in a panel to its right.
/// The picture is as wide as the image plus the panel and as high as the taller of the two; below a
/// shorter image it has the panel's background. Coordinates of `db` outside the image are clipped;
/// a database without an object gives the dimmed image with a "no object" note in the legend.
///
/// ```
/// use graspd::database::{GraspDatabase, ImageInfo};
/// let gray = image::GrayImage::new(64, 48);
/// let info = ImageInfo { width: 64, height: 48 };
/// let db = GraspDatabase::empty(info, graspd::params::PlanParams::default(), Vec::new());
/// let picture = graspd::overlay::render(&gray, &db);
/// assert!(picture.width() > 64 && picture.height() >= 48);
/// assert_eq!(picture[(10, 10)], graspd::overlay::dimmed(0));
/// assert!(graspd::overlay::encode_png(&picture).starts_with(b"\x89PNG"));
/// ```
pub fn render(gray: &GrayImage, db: &GraspDatabase) -> RgbImage {
    let (plan, style, drawn) = plan_picture(gray, db);
    beside(&plan, &legend::panel(style, db, &drawn))
}

/// The layers drawn on the dimmed image, the image's size; the sizes they used and the layers that
/// drew something.
fn plan_picture(
    gray: &GrayImage,
    db: &GraspDatabase,
) -> (RgbImage, canvas::Style, Vec<&'static layers::Layer>) {
    let base = RgbImage::from_fn(gray.width(), gray.height(), |x, y| dimmed(gray[(x, y)].0[0]));
    let mut canvas = Canvas::new(base);
    let views: Vec<ObjectView> = db.objects.iter().map(|o| ObjectView::of(db, o)).collect();
    let mut drawn = Vec::with_capacity(layers::LAYERS.len());
    for layer in layers::LAYERS {
        let mut items = 0;
        for view in &views {
            items += (layer.draw)(&mut canvas, view, layer.colour);
        }
        if items > 0 {
            drawn.push(layer);
        }
    }
    let style = canvas.style;
    (canvas.into_picture(), style, drawn)
}

/// Rank of an object's own best grasp when it is not among the scene's best: drawn like a lower
/// rank, without a number.
pub const OWN_BEST: usize = usize::MAX;

/// One object as the layers draw it: the object, and the grasps shown on it with their ranks in
/// the scene's `best` (1 = the scene's best), or its own best grasp ([`OWN_BEST`]) when none of the
/// scene's best is on it.
pub struct ObjectView<'a> {
    pub object: &'a SceneObject,
    /// Highest rank first.
    pub ranked: Vec<(usize, &'a Grasp)>,
    /// The scene the object is in, so that its marks can keep off the other objects.
    pub scene: &'a GraspDatabase,
}

impl<'a> ObjectView<'a> {
    pub fn of(db: &'a GraspDatabase, object: &'a SceneObject) -> Self {
        let mut ranked: Vec<(usize, &Grasp)> = db
            .best
            .iter()
            .enumerate()
            .filter(|(_, b)| b.object == object.id)
            .map(|(i, b)| (i + 1, &b.grasp))
            .collect();
        if ranked.is_empty()
            && let Some(own) = object.grasps.best.first()
        {
            ranked.push((OWN_BEST, own));
        }
        Self {
            object,
            ranked,
            scene: db,
        }
    }
}

/// `left` and `right` side by side, top-aligned, on the legend's background.
fn beside(left: &RgbImage, right: &RgbImage) -> RgbImage {
    let width = left.width().saturating_add(right.width());
    let height = left.height().max(right.height());
    let mut picture = RgbImage::from_pixel(width, height, legend::BACKGROUND);
    image::imageops::replace(&mut picture, left, 0, 0);
    image::imageops::replace(&mut picture, right, i64::from(left.width()), 0);
    picture
}

/// The picture as PNG bytes. Encoding into memory cannot fail for a picture with pixels; one with
/// zero width or height, which PNG cannot represent (and the decoder never produces), gives no bytes.
pub fn encode_png(picture: &RgbImage) -> Vec<u8> {
    let mut bytes = Vec::new();
    let written = PngEncoder::new(&mut bytes).write_image(
        picture.as_raw(),
        picture.width(),
        picture.height(),
        ExtendedColorType::Rgb8,
    );
    match written {
        Ok(()) => bytes,
        Err(_) => Vec::new(),
    }
}

#[cfg(test)]
mod tests;
