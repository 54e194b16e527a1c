//! Otsu's threshold (N. Otsu, 1979): the histogram split that maximises the between-class variance.
//!
//! For a histogram h over levels 0..n and a split {<= t} | {> t} with class weights w0, w1 and
//! class means mu0, mu1, the between-class variance is sigma_b^2(t) = w0 w1 (mu0 - mu1)^2 / N^2.
//! One sweep over the levels with running sums evaluates every t, so the cost is O(n) after the
//! O(pixels) histogram. Where several levels give the same split (empty bins between two occupied
//! ones), the middle of that run of levels is taken, so a two-level image is cut halfway between
//! its levels rather than just above the lower one.
//!
//! Kept over imageproc 0.27's `otsu_level`: the same level and instruction count on the bench
//! images but 1.7x the time at 640x480, 1.8x at 1280x960 (one histogram where ours keeps four), and
//! it only returns the level of a u8 image (no class means, no Sobel-magnitude histogram).

use image::GrayImage;

/// The best split of a histogram: class 0 is levels `<= level`, class 1 is levels `> level`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OtsuSplit {
    pub level: usize,
    /// Mean level of class 0 (the dark class for grey images).
    pub low_mean: f64,
    /// Mean level of class 1 (the light class for grey images).
    pub high_mean: f64,
    pub low_count: u64,
    pub high_count: u64,
}

impl OtsuSplit {
    /// The distance between the two class means, in levels.
    pub fn contrast(&self) -> f64 {
        self.high_mean - self.low_mean
    }
}

/// The Otsu split of `histogram`; `None` when fewer than two levels are occupied.
pub fn otsu_split(histogram: &[u64]) -> Option<OtsuSplit> {
    let total: u64 = histogram.iter().sum();
    let total_sum: f64 = histogram
        .iter()
        .enumerate()
        .map(|(t, &c)| t as f64 * c as f64)
        .sum();
    let mut low_count = 0u64;
    let mut low_sum = 0f64;
    let mut best: Option<(f64, usize)> = None;
    for (t, &c) in histogram.iter().enumerate() {
        low_count += c;
        low_sum += t as f64 * c as f64;
        let high_count = total - low_count;
        if low_count == 0 || high_count == 0 {
            continue;
        }
        let mu0 = low_sum / low_count as f64;
        let mu1 = (total_sum - low_sum) / high_count as f64;
        let between = low_count as f64 * high_count as f64 * (mu1 - mu0) * (mu1 - mu0);
        // Strictly greater: the first maximum wins, deterministically.
        if best.is_none_or(|(b, _)| between > b) {
            best = Some((between, t));
        }
    }
    let (_, first) = best?;
    // Levels first..=last with empty bins after `first` give the same classes.
    let mut last = first;
    while last + 1 < histogram.len() && histogram[last + 1] == 0 {
        last += 1;
    }
    let level = (first + last) / 2;
    let low_count: u64 = histogram[..=level].iter().sum();
    let low_sum: f64 = histogram[..=level]
        .iter()
        .enumerate()
        .map(|(t, &c)| t as f64 * c as f64)
        .sum();
    let high_count = total - low_count;
    Some(OtsuSplit {
        level,
        low_mean: low_sum / low_count as f64,
        high_mean: (total_sum - low_sum) / high_count as f64,
        low_count,
        high_count,
    })
}

/// The grey-level histogram of an image.
pub fn grey_histogram(gray: &GrayImage) -> [u64; 256] {
    // Four partial histograms: runs of equal pixels would otherwise make every increment wait
    // for the previous one to the same bin.
    let mut partial = [[0u32; 256]; 4];
    let mut histogram = [0u64; 256];
    // u32 counters are flushed before they could overflow.
    for chunk in gray.as_raw().chunks(1 << 30) {
        let mut quads = chunk.chunks_exact(4);
        for q in &mut quads {
            partial[0][q[0] as usize] += 1;
            partial[1][q[1] as usize] += 1;
            partial[2][q[2] as usize] += 1;
            partial[3][q[3] as usize] += 1;
        }
        for &v in quads.remainder() {
            partial[0][v as usize] += 1;
        }
        for p in partial.iter_mut() {
            for (h, c) in histogram.iter_mut().zip(p.iter_mut()) {
                *h += *c as u64;
                *c = 0;
            }
        }
    }
    histogram
}

/// Otsu's grey threshold: object/background split `<= level` | `> level`; `None` for an image
/// with a single grey level.
///
/// ```
/// let gray = image::GrayImage::from_fn(4, 1, |x, _| image::Luma([if x < 2 { 10 } else { 200 }]));
/// assert_eq!(graspd::mask::otsu::otsu_level(&gray), Some(104));
/// ```
pub fn otsu_level(gray: &GrayImage) -> Option<u8> {
    otsu_split(&grey_histogram(gray)).and_then(|s| u8::try_from(s.level).ok())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bimodal_histogram_is_split_between_its_modes_with_exact_class_means() {
        // Two bell-shaped modes around 60 and 180, the dark one twice as heavy.
        let mut h = [0u64; 256];
        for d in -10i32..=10 {
            let weight = (100.0 * (-(d * d) as f64 / 18.0).exp()).round() as u64;
            h[(60 + d) as usize] += 2 * weight;
            h[(180 + d) as usize] += weight;
        }
        let split = otsu_split(&h).unwrap();
        assert!((70..170).contains(&split.level), "level {}", split.level);
        assert!(
            (split.low_mean - 60.0).abs() < 1e-9,
            "low mean {} (tolerance 1e-9)",
            split.low_mean
        );
        assert!(
            (split.high_mean - 180.0).abs() < 1e-9,
            "high mean {} (tolerance 1e-9)",
            split.high_mean
        );
        assert_eq!(split.low_count, 2 * split.high_count);
    }

    #[test]
    fn two_grey_levels_are_cut_halfway_between_them() {
        let mut h = [0u64; 256];
        h[50] = 30;
        h[200] = 70;
        let split = otsu_split(&h).unwrap();
        assert_eq!(split.level, (50 + 199) / 2);
        assert_eq!((split.low_count, split.high_count), (30, 70));
        assert!((split.contrast() - 150.0).abs() < 1e-12, "tolerance 1e-12");
    }

    #[test]
    fn adjacent_levels_split_between_them() {
        let mut h = [0u64; 256];
        h[0] = 5;
        h[1] = 5;
        assert_eq!(otsu_split(&h).unwrap().level, 0);
        h = [0; 256];
        h[254] = 1;
        h[255] = 9;
        assert_eq!(otsu_split(&h).unwrap().level, 254);
    }

    #[test]
    fn a_histogram_with_one_occupied_level_or_none_has_no_split() {
        let mut h = [0u64; 256];
        assert!(otsu_split(&h).is_none());
        h[128] = 1000;
        assert!(otsu_split(&h).is_none());
        assert!(otsu_split(&[]).is_none());
    }

    #[test]
    fn histograms_count_every_pixel() {
        let gray = GrayImage::from_fn(16, 16, |x, y| image::Luma([(x * 16 + y) as u8]));
        let h = grey_histogram(&gray);
        assert!(h.iter().all(|&c| c == 1));
    }
}
