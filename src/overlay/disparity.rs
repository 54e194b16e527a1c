//! The false-colour picture of a disparity map: disparity d of a pixel shown as a blue (far, d = 0)
//! to red (near, d = the map's largest disparity rounded up) ramp, black where there is none, with a
//! scale bar labelled in pixels of disparity below the map.

use super::canvas::{Canvas, TEXT_PX, text_size_px};
use crate::stereo::disparity::DisparityMap;
use image::{Rgb, RgbImage};

/// Height of the scale bar's strip under the map, px.
const BAR_STRIP_PX: u32 = 28;
/// The picture is at least this wide, so that the scale bar's labels fit.
const MIN_WIDTH_PX: u32 = 64;

/// The false-colour picture of `map`, as wide as the map (at least 64 px) and 28 px higher.
pub fn picture(map: &DisparityMap) -> RgbImage {
    let max = map
        .disparity
        .iter()
        .copied()
        .fold(0.0f32, f32::max)
        .ceil()
        .max(1.0);
    let (w, h) = (map.width.max(MIN_WIDTH_PX), map.height);
    let mut picture = RgbImage::new(w, h + BAR_STRIP_PX);
    for (i, &d) in map.disparity.iter().enumerate() {
        let (x, y) = ((i % map.width as usize) as u32, (i / map.width as usize) as u32);
        let colour = if d >= 0.0 {
            false_colour(d / max)
        } else {
            Rgb([0, 0, 0])
        };
        picture.put_pixel(x, y, colour);
    }
    for x in 0..w {
        let colour = false_colour(x as f32 / (w - 1) as f32);
        for y in h + 2..h + 10 {
            picture.put_pixel(x, y, colour);
        }
    }
    let mut canvas = Canvas::new(picture);
    let ticks = 4;
    for t in 0..=ticks {
        let value = max * t as f32 / ticks as f32;
        let label = format!("{value:.0}");
        let (tw, _) = text_size_px(&label, TEXT_PX);
        let x = (f64::from(w - 1) * f64::from(t) / f64::from(ticks)) as i64;
        let x = (x - tw / 2).clamp(0, i64::from(w) - tw);
        canvas.text(x, i64::from(h) + 12, &label, TEXT_PX, Rgb([255, 255, 255]));
    }
    let unit = "px";
    let (uw, _) = text_size_px(unit, TEXT_PX);
    canvas.text(
        i64::from(w) / 2 - uw / 2 - 24,
        i64::from(h) + 12,
        unit,
        TEXT_PX,
        Rgb([200, 200, 200]),
    );
    canvas.into_picture()
}

/// [`picture`] as PNG bytes.
pub fn png(map: &DisparityMap) -> Vec<u8> {
    super::encode_png(&picture(map))
}

/// A blue-cyan-green-yellow-red ramp for t in [0, 1] (far = blue, near = red).
fn false_colour(t: f32) -> Rgb<u8> {
    let t = t.clamp(0.0, 1.0) * 4.0;
    let (r, g, b) = match t {
        t if t < 1.0 => (0.0, t, 1.0),
        t if t < 2.0 => (0.0, 1.0, 2.0 - t),
        t if t < 3.0 => (t - 2.0, 1.0, 0.0),
        t => (1.0, 4.0 - t, 0.0),
    };
    Rgb([(r * 255.0) as u8, (g * 255.0) as u8, (b * 255.0) as u8])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_narrow_map_gets_a_picture_wide_enough_for_its_scale_bar() {
        let map = DisparityMap {
            width: 2,
            height: 1,
            disparity: vec![DisparityMap::INVALID, 12.5],
        };
        let colour = image::load_from_memory(&png(&map)).map(|d| d.to_rgb8());
        assert!(colour.is_ok(), "the PNG decodes");
        let Ok(colour) = colour else { return };
        assert_eq!(colour.dimensions(), (64, 1 + BAR_STRIP_PX));
        // No disparity is black; the largest (12.5, scaled to 13) is near red.
        assert_eq!(colour[(0, 0)], Rgb([0, 0, 0]));
        assert_eq!(colour[(1, 0)], false_colour(12.5 / 13.0));
        assert_eq!(false_colour(0.0), Rgb([0, 0, 255]));
        assert_eq!(false_colour(1.0), Rgb([255, 0, 0]));
    }
}
