//! Robust noise scale of a residual: sigma = 1.4826 median |x - median x| (the MAD, scaled so that
//! it equals the standard deviation of Gaussian noise), read off a histogram.
//!
//! Why the MAD: the residual of a picture against its surface model is noise plus the objects, and
//! the objects are a minority of the pixels; the median and the MAD ignore them as long as they
//! cover less than half the picture, where a standard deviation would be dominated by them.
//!
//! Why a histogram: residuals are bounded (grey levels, [-256, 256)), so a histogram of
//! [`BINS_PER_GREY`] bins per grey level gives the median and the MAD in two linear passes over
//! the bins (no sort, no copy of the samples), to within half a bin (1/16 grey).

/// Histogram resolution, bins per grey level.
pub const BINS_PER_GREY: f64 = 8.0;

/// Residuals are clamped to [-RANGE_GREY, RANGE_GREY).
const RANGE_GREY: f64 = 256.0;

const BINS: usize = (2.0 * RANGE_GREY * BINS_PER_GREY) as usize;

/// 1 / Phi^-1(3/4): the MAD of a Gaussian times this is its standard deviation.
pub const MAD_TO_SIGMA: f64 = 1.4826;

/// A histogram of residuals in grey levels, to read the median and the MAD from.
#[derive(Clone, Debug)]
pub struct ResidualHistogram {
    counts: Vec<u32>,
    total: u64,
}

impl Default for ResidualHistogram {
    fn default() -> Self {
        Self {
            counts: vec![0; BINS],
            total: 0,
        }
    }
}

/// Median and robust standard deviation of the residuals added, grey levels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobustScale {
    pub median: f64,
    pub sigma: f64,
}

impl ResidualHistogram {
    #[inline]
    pub fn add(&mut self, residual_grey: f32) {
        let bin = ((residual_grey as f64 + RANGE_GREY) * BINS_PER_GREY) as isize;
        let bin = bin.clamp(0, BINS as isize - 1) as usize;
        self.counts[bin] += 1;
        self.total += 1;
    }

    pub fn count(&self) -> u64 {
        self.total
    }

    /// The median and MAD-sigma of what was added; `None` when nothing was.
    pub fn scale(&self) -> Option<RobustScale> {
        if self.total == 0 {
            return None;
        }
        let centre = |bin: usize| (bin as f64 + 0.5) / BINS_PER_GREY - RANGE_GREY;
        let median_bin = quantile_bin(self.counts.iter().copied(), self.total);
        let median = centre(median_bin);
        // |x - median| in the same bins: bin b sits |b - median_bin| bins away.
        let mut deviations = vec![0u32; BINS];
        for (bin, &c) in self.counts.iter().enumerate() {
            deviations[bin.abs_diff(median_bin)] += c;
        }
        let mad_bins = quantile_bin(deviations.iter().copied(), self.total);
        // A deviation bin d holds distances in [d - 1/2, d + 1/2] bins: its centre is d.
        let mad = mad_bins as f64 / BINS_PER_GREY;
        Some(RobustScale {
            median,
            sigma: MAD_TO_SIGMA * mad,
        })
    }
}

/// The first bin at which the running count reaches half of `total`.
fn quantile_bin(counts: impl Iterator<Item = u32>, total: u64) -> usize {
    let half = total.div_ceil(2);
    let mut running = 0u64;
    for (bin, c) in counts.enumerate() {
        running += c as u64;
        if running >= half {
            return bin;
        }
    }
    BINS - 1
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic standard normal sample (Box-Muller on a 64-bit LCG).
    fn normals(n: usize, seed: u64) -> Vec<f64> {
        let mut state = seed;
        let mut uniform = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| {
                let (u, v) = (uniform(), uniform());
                (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
            })
            .collect()
    }

    #[test]
    fn gaussian_noise_gives_its_sigma_and_a_minority_of_outliers_does_not_move_it() {
        let mut h = ResidualHistogram::default();
        for x in normals(40_000, 7) {
            h.add((3.0 + 2.5 * x) as f32);
        }
        let clean = h.scale().unwrap();
        // Sampling error of the median and the MAD with 40 000 samples is ~0.02 grey.
        assert!((clean.median - 3.0).abs() < 0.1, "{clean:?}");
        assert!((clean.sigma - 2.5).abs() < 0.1, "{clean:?}");
        // 20 % objects at +80 grey: a standard deviation would be 32; the MAD-sigma grows to ~3.46
        // (the median moves to the 62.5th percentile of the noise).
        for _ in 0..10_000 {
            h.add(83.0);
        }
        let dirty = h.scale().unwrap();
        assert!(dirty.sigma < 3.7, "{dirty:?}");
    }

    #[test]
    fn empty_and_constant_inputs() {
        assert_eq!(ResidualHistogram::default().scale(), None);
        let mut h = ResidualHistogram::default();
        for _ in 0..10 {
            h.add(-4.0);
        }
        let s = h.scale().unwrap();
        assert!((s.median + 4.0).abs() <= 1.0 / BINS_PER_GREY, "{s:?}");
        assert_eq!(s.sigma, 0.0);
        // Out-of-range residuals are clamped, not a panic.
        h.add(f32::INFINITY);
        h.add(f32::NAN);
        h.add(-1e9);
        assert_eq!(h.count(), 13);
    }
}
