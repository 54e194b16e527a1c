//! Semi-global matching (Hirschmueller 2008) on census costs, with winner-take-all, a uniqueness
//! ratio, a left-right check and sub-pixel parabola refinement.
//!
//! Along each path direction r the aggregated cost is the recursion
//! `L_r(p, d) = C(p, d) + min(L_r(p-r, d), L_r(p-r, d-1) + P1, L_r(p-r, d+1) + P1,
//! min_k L_r(p-r, k) + P2) - min_k L_r(p-r, k)`, and `S(p, d) = sum_r L_r(p, d)`. Each `L_r` stays
//! below `C_max + P2`, so u16 holds the sum of eight paths for the penalties the parameters allow.
//!
//! Five paths (the default, OpenCV's `MODE_SGBM`): one top-to-bottom sweep runs down, the two
//! downward diagonals and both horizontal directions, so a row's S is final as soon as its row is
//! done and the winner-take-all for both images runs on it at once; only one row of S exists.
//! Four and eight paths take two sweeps: top to bottom writes S into a u16 volume, bottom to top adds
//! the mirrored paths and then runs the winner-take-all. Costs are computed per row from the census
//! codes. Inside a row the non-horizontal paths only read the previous row, so they run in parallel
//! over chunks of columns. The disparity axis is innermost and padded to whole 16-lane vectors;
//! the kernels work on fixed-size `[_; 16]` blocks, which the compiler turns into one vector
//! operation each (16 u16 lanes with AVX2, two 8-lane halves otherwise).

use super::census::CensusImage;
use super::simd::{Isa, dispatch};
use rayon::prelude::*;

/// Which aggregation paths are used.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Paths {
    /// Horizontal and vertical, both ways.
    Four,
    /// Left to right, right to left, down, and the two downward diagonals: one top-to-bottom sweep
    /// with no cost volume (OpenCV's `MODE_SGBM`).
    Five,
    /// Also the four diagonals.
    Eight,
}

/// What the matcher needs, already validated by [`super::disparity::DisparityParams`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SgmSettings {
    pub min_disparity: usize,
    pub num_disparities: usize,
    pub p1: u16,
    pub p2: u16,
    pub paths: Paths,
    pub uniqueness_pct: u32,
    /// Largest |d_left - d_right| accepted by the left-right check, px; `None` skips the check.
    pub lr_max_diff: Option<u32>,
    /// Cost of a disparity whose match falls outside the right image.
    pub out_of_view_cost: u8,
}

/// The marker of a pixel without a disparity.
pub const INVALID: f32 = -1.0;

const SENTINEL: u16 = u16::MAX;
/// S of a disparity without a match, in the winner-take-all.
const NO_MATCH: u16 = u16::MAX;
/// u16 lanes of an AVX2 vector.
const LANES: usize = 16;
/// Columns per parallel task in the row sweeps.
const CHUNK_PX: usize = 64;

/// Disparity of every pixel of the left image (row-major), [`INVALID`] where the checks fail.
pub fn sgm_disparity(left: &CensusImage, right: &CensusImage, s: &SgmSettings) -> Vec<f32> {
    sgm_disparity_with(Isa::detect(), left, right, s)
}

/// [`sgm_disparity`] with the given kernels (the tests compare the portable ones with AVX2).
fn sgm_disparity_with(isa: Isa, left: &CensusImage, right: &CensusImage, s: &SgmSettings) -> Vec<f32> {
    let (w, h) = (left.width, left.height);
    let mut disparity = vec![INVALID; w * h];
    if w == 0 || h == 0 || s.num_disparities == 0 {
        return disparity;
    }
    // The cost and path rows are padded to whole 16-lane vectors, so the recursion has no scalar
    // tail; the padding disparities cost as much as a match outside the right image, and the
    // winner-take-all never picks them.
    let nd = s.num_disparities.next_multiple_of(LANES);
    let e = nd + 2;
    let lanes = match s.paths {
        Paths::Four => 1,
        Paths::Five | Paths::Eight => 3,
    };
    // With five paths a row's S is final once its row is done, so one row of S suffices.
    let one_sweep = s.paths == Paths::Five;
    let mut volume = vec![0u16; if one_sweep { w * nd } else { w * h * nd }];
    let mut cost = vec![0u8; w * nd];
    let mut reversed = vec![0u64; w];
    let mut prev = vec![0u16; w * lanes * e];
    let mut cur = vec![0u16; w * lanes * e];
    let mut prev_min = vec![[0u16; 3]; w];
    let mut cur_min = vec![[0u16; 3]; w];
    let mut line = vec![0u16; 2 * e];
    let zeros = vec![0u16; e];
    let mut scratch = WtaScratch {
        right_packed: vec![u32::MAX; w + nd],
        right_best: vec![-1; w],
        left_winner: vec![u32::MAX; w],
    };

    let passes: &[Sweep] = if one_sweep {
        &[Sweep::Down]
    } else {
        &[Sweep::Down, Sweep::Up]
    };
    for &pass in passes {
        prev.fill(0);
        prev_min.fill([0; 3]);
        let rows: Vec<usize> = match pass {
            Sweep::Down => (0..h).collect(),
            Sweep::Up => (0..h).rev().collect(),
        };
        for y in rows {
            for (r, &c) in reversed.iter_mut().zip(right.row(y).iter().rev()) {
                *r = c;
            }
            dispatch!(isa, cost_row(left.row(y), &reversed, s, nd, &mut cost));
            let acc = if one_sweep {
                // No need to clear it: the first paths assign S instead of adding to it.
                &mut volume[..]
            } else {
                &mut volume[y * w * nd..(y + 1) * w * nd]
            };
            let ctx = RowContext {
                cost: &cost,
                prev: &prev,
                prev_min: &prev_min,
                zeros: &zeros,
                w,
                nd,
                lanes,
                p1: s.p1,
                p2: s.p2,
                assign: pass == Sweep::Down,
            };
            cur.par_chunks_mut(CHUNK_PX * lanes * e)
                .zip(cur_min.par_chunks_mut(CHUNK_PX))
                .zip(acc.par_chunks_mut(CHUNK_PX * nd))
                .enumerate()
                .for_each(|(chunk, ((out, out_min), acc))| {
                    dispatch!(isa, paths_row(&ctx, chunk * CHUNK_PX, out, out_min, acc))
                });
            dispatch!(isa, horizontal(&cost, nd, s.p1, s.p2, pass, &mut line, acc));
            if one_sweep {
                dispatch!(isa, horizontal(&cost, nd, s.p1, s.p2, Sweep::Up, &mut line, acc));
            }
            std::mem::swap(&mut prev, &mut cur);
            std::mem::swap(&mut prev_min, &mut cur_min);
            if pass == Sweep::Up || one_sweep {
                let out = &mut disparity[y * w..(y + 1) * w];
                dispatch!(isa, winner_take_all(acc, s, nd, &mut scratch, out));
            }
        }
    }
    disparity
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{RowContext, SgmSettings, Sweep, WtaScratch};

    #[target_feature(enable = "avx2,popcnt")]
    pub(super) fn cost_row(left: &[u64], reversed: &[u64], s: &SgmSettings, stride: usize, out: &mut [u8]) {
        super::cost_row(left, reversed, s, stride, out)
    }

    #[target_feature(enable = "avx2,popcnt")]
    pub(super) fn paths_row(
        ctx: &RowContext<'_>,
        x0: usize,
        out: &mut [u16],
        out_min: &mut [[u16; 3]],
        acc: &mut [u16],
    ) {
        super::paths_row(ctx, x0, out, out_min, acc)
    }

    #[target_feature(enable = "avx2,popcnt")]
    pub(super) fn horizontal(
        cost: &[u8],
        nd: usize,
        p1: u16,
        p2: u16,
        sweep: Sweep,
        line: &mut [u16],
        acc: &mut [u16],
    ) {
        super::horizontal(cost, nd, p1, p2, sweep, line, acc)
    }

    #[target_feature(enable = "avx2,popcnt")]
    pub(super) fn winner_take_all(
        acc: &mut [u16],
        s: &SgmSettings,
        stride: usize,
        scratch: &mut WtaScratch,
        out: &mut [f32],
    ) {
        super::winner_take_all(acc, s, stride, scratch, out)
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Sweep {
    Down,
    Up,
}

/// C(x, k) for d = min_disparity + k at `out[x * stride + k]`: Hamming distance of left(x) and
/// right(x - d). `reversed` is the right row reversed, so the right codes for increasing d are
/// contiguous.
#[inline(always)]
fn cost_row(left: &[u64], reversed: &[u64], s: &SgmSettings, stride: usize, out: &mut [u8]) {
    let (w, nd, dmin) = (left.len(), s.num_disparities, s.min_disparity);
    for (x, (o, &code)) in out.chunks_exact_mut(stride).zip(left).enumerate() {
        let valid = if x >= dmin { (x - dmin + 1).min(nd) } else { 0 };
        if valid > 0 {
            let start = w - 1 - x + dmin;
            for (c, &r) in o[..valid].iter_mut().zip(&reversed[start..start + valid]) {
                *c = (code ^ r).count_ones() as u8;
            }
        }
        o[valid..].fill(s.out_of_view_cost);
    }
}

/// `LANES` consecutive values of `s` from `at` as an array, so that the loops over them have a
/// fixed length and become one vector operation each (the range is always in bounds: the rows are
/// padded to whole vectors, and the fallback is never taken).
#[inline(always)]
fn lanes<T: Copy + Default>(s: &[T], at: usize) -> [T; LANES] {
    <[T; LANES]>::try_from(&s[at..at + LANES]).unwrap_or([T::default(); LANES])
}

/// The recursion for disparities `d0 .. d0 + LANES` from the previous L (`prev`, with a sentinel on
/// each side, so `prev[d + 1]` is L(p - r, d)).
#[inline(always)]
fn recur(prev: &[u16], d0: usize, cost: &[u8], jump: u16, prev_min: u16, p1: u16) -> [u16; LANES] {
    let (below, same, above) = (lanes(prev, d0), lanes(prev, d0 + 1), lanes(prev, d0 + 2));
    let c = lanes(cost, d0);
    let mut v = [0u16; LANES];
    for i in 0..LANES {
        let best = same[i]
            .min(below[i].saturating_add(p1))
            .min(above[i].saturating_add(p1))
            .min(jump);
        // best >= prev_min (every L(p - r, .) is), and best - prev_min <= P2.
        v[i] = u16::from(c[i]) + (best - prev_min);
    }
    v
}

/// One step of the path recursion: `out` (sentinel, L(p, 0..nd), sentinel) from `prev` (the same
/// layout at p - r) and its minimum; adds L into `acc` and returns min_d L(p, d). `cost.len()` is a
/// multiple of `LANES`.
#[inline(always)]
fn step(prev: &[u16], prev_min: u16, cost: &[u8], p1: u16, p2: u16, out: &mut [u16], acc: &mut [u16]) -> u16 {
    let nd = cost.len();
    let jump = prev_min.saturating_add(p2);
    let mut mins = [SENTINEL; LANES];
    for d0 in (0..nd).step_by(LANES) {
        let v = recur(prev, d0, cost, jump, prev_min, p1);
        out[d0 + 1..d0 + 1 + LANES].copy_from_slice(&v);
        let a = &mut acc[d0..d0 + LANES];
        for i in 0..LANES {
            a[i] = a[i].saturating_add(v[i]);
            mins[i] = mins[i].min(v[i]);
        }
    }
    out[0] = SENTINEL;
    out[nd + 1] = SENTINEL;
    min_of(&mins)
}

#[inline(always)]
fn min_of(v: &[u16; LANES]) -> u16 {
    let mut m = SENTINEL;
    for &x in v {
        m = m.min(x);
    }
    m
}

/// [`step`] for the three non-horizontal paths of one pixel at once, adding their sum to `acc` in
/// one pass (the S row is the largest thing the sweep touches), or with `assign` storing it: the
/// first paths of the top-to-bottom sweep start S.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn step3(
    prev: [&[u16]; 3],
    prev_min: [u16; 3],
    cost: &[u8],
    p1: u16,
    p2: u16,
    out: &mut [u16],
    acc: &mut [u16],
    assign: bool,
) -> [u16; 3] {
    let nd = cost.len();
    let e = nd + 2;
    let jump = [
        prev_min[0].saturating_add(p2),
        prev_min[1].saturating_add(p2),
        prev_min[2].saturating_add(p2),
    ];
    let mut mins = [[SENTINEL; LANES]; 3];
    for d0 in (0..nd).step_by(LANES) {
        // Three explicit calls: a closure over [0, 1, 2] would not be inlined into the AVX2 copy.
        let v = [
            recur(prev[0], d0, cost, jump[0], prev_min[0], p1),
            recur(prev[1], d0, cost, jump[1], prev_min[1], p1),
            recur(prev[2], d0, cost, jump[2], prev_min[2], p1),
        ];
        // The choice is made once per block: inside the lane loop it would stop the vectorising.
        let old = if assign { [0; LANES] } else { lanes(acc, d0) };
        let mut new = [0u16; LANES];
        for i in 0..LANES {
            new[i] = old[i].saturating_add(v[0][i].saturating_add(v[1][i]).saturating_add(v[2][i]));
        }
        acc[d0..d0 + LANES].copy_from_slice(&new);
        for k in 0..3 {
            out[k * e + d0 + 1..k * e + d0 + 1 + LANES].copy_from_slice(&v[k]);
            for i in 0..LANES {
                mins[k][i] = mins[k][i].min(v[k][i]);
            }
        }
    }
    for k in 0..3 {
        out[k * e] = SENTINEL;
        out[k * e + nd + 1] = SENTINEL;
    }
    [min_of(&mins[0]), min_of(&mins[1]), min_of(&mins[2])]
}

struct RowContext<'a> {
    cost: &'a [u8],
    prev: &'a [u16],
    prev_min: &'a [[u16; 3]],
    zeros: &'a [u16],
    w: usize,
    nd: usize,
    lanes: usize,
    p1: u16,
    p2: u16,
    /// Store the three paths' sum into S instead of adding it (the first paths of a fresh S).
    assign: bool,
}

impl RowContext<'_> {
    /// The vertical path (lane 0) and with eight paths the two diagonals (lanes 1: from x - 1,
    /// 2: from x + 1) of the columns starting at `x0`. A missing predecessor (first row, image side)
    /// reads as zeros, which makes L = C there.
    #[inline(always)]
    fn paths_from_previous_row(&self, x0: usize, out: &mut [u16], out_min: &mut [[u16; 3]], acc: &mut [u16]) {
        let (nd, e, lanes) = (self.nd, self.nd + 2, self.lanes);
        for (lx, (out, out_min)) in out
            .chunks_exact_mut(lanes * e)
            .zip(out_min.iter_mut())
            .enumerate()
        {
            let x = x0 + lx;
            let cost = &self.cost[x * nd..(x + 1) * nd];
            let acc = &mut acc[lx * nd..(lx + 1) * nd];
            let lane = |px: Option<usize>, k: usize| -> (&[u16], u16) {
                match px {
                    Some(px) if px < self.w => (
                        &self.prev[(px * lanes + k) * e..(px * lanes + k + 1) * e],
                        self.prev_min[px][k],
                    ),
                    _ => (self.zeros, 0),
                }
            };
            let (pv, mv) = lane(Some(x), 0);
            if lanes == 3 {
                let (pa, ma) = lane(x.checked_sub(1), 1);
                let (pb, mb) = lane(Some(x + 1), 2);
                *out_min = step3(
                    [pv, pa, pb],
                    [mv, ma, mb],
                    cost,
                    self.p1,
                    self.p2,
                    out,
                    acc,
                    self.assign,
                );
            } else {
                out_min[0] = step(pv, mv, cost, self.p1, self.p2, &mut out[..e], acc);
            }
        }
    }
}

#[inline(always)]
fn paths_row(ctx: &RowContext<'_>, x0: usize, out: &mut [u16], out_min: &mut [[u16; 3]], acc: &mut [u16]) {
    ctx.paths_from_previous_row(x0, out, out_min, acc)
}

/// The horizontal path of one row: left to right on the way down, right to left on the way up.
#[inline(always)]
fn horizontal(cost: &[u8], nd: usize, p1: u16, p2: u16, sweep: Sweep, line: &mut [u16], acc: &mut [u16]) {
    let e = nd + 2;
    let w = cost.len() / nd;
    let (a, b) = line.split_at_mut(e);
    a.fill(0);
    let (mut prev, mut out) = (a, b);
    let mut prev_min = 0u16;
    for i in 0..w {
        let x = match sweep {
            Sweep::Down => i,
            Sweep::Up => w - 1 - i,
        };
        prev_min = step(
            prev,
            prev_min,
            &cost[x * nd..(x + 1) * nd],
            p1,
            p2,
            out,
            &mut acc[x * nd..(x + 1) * nd],
        );
        std::mem::swap(&mut prev, &mut out);
    }
}

/// Per-row buffers of the winner-take-all: packed (S << 16 | k) minima of the right pixels (in
/// reverse order, `stride` cells longer than the row) and of the left pixels, and the right
/// pixels' winning k (-1 for none).
struct WtaScratch {
    right_packed: Vec<u32>,
    right_best: Vec<i32>,
    left_winner: Vec<u32>,
}

/// `S << 16 | k` for the `LANES` disparities from `k0` of one pixel's S: the minimum of packed
/// values carries its argmin, ties going to the smaller k.
#[inline(always)]
fn packed(sp: &[u16], k0: usize) -> [u32; LANES] {
    let v = lanes(sp, k0);
    let mut out = [0u32; LANES];
    for i in 0..LANES {
        out[i] = u32::from(v[i]) << 16 | (k0 + i) as u32;
    }
    out
}

#[inline(always)]
fn min_packed(v: &[u32; LANES]) -> u32 {
    let mut m = u32::MAX;
    for &x in v {
        m = m.min(x);
    }
    m
}

/// Winner-take-all on one row's final S (pixel x at `acc[x * stride..]`) for the left image, with
/// uniqueness, sub-pixel parabola and the left-right check against the right image's own winners,
/// read from the same S.
#[inline(always)]
fn winner_take_all(
    acc: &mut [u16],
    s: &SgmSettings,
    stride: usize,
    scratch: &mut WtaScratch,
    out: &mut [f32],
) {
    let (nd, dmin, w) = (s.num_disparities, s.min_disparity, out.len());
    let valid_at = |x: usize| if x >= dmin { (x - dmin + 1).min(nd) } else { 0 };
    // Disparities without a match (outside the right image, or padding) get the largest S, which
    // no real S reaches (five or eight paths of at most C_max + P2 each stay far below it), so the
    // vector loops below run over whole rows without masks.
    for (x, sp) in acc.chunks_exact_mut(stride).enumerate() {
        sp[valid_at(x)..].fill(NO_MATCH);
    }
    let acc = &*acc;
    let WtaScratch {
        right_packed,
        right_best,
        left_winner,
    } = scratch;
    // One pass over S finds each left pixel's winner and, for the left-right check, each right
    // pixel's: right pixel xr matches left pixel xr + d, so its winner is the min over d of
    // S(xr + d, d); visiting the left pixels in order, the right pixels x - d for increasing d are
    // contiguous in a reversed array (`right_packed` has `stride` spare cells at its end). The
    // pixels go in LANES interleaved passes: the windows of consecutive pixels then lie a whole
    // vector apart, so every load meets an earlier store at the same address instead of straddling
    // two (a store-forwarding stall per vector otherwise). The mins do not depend on the order.
    let check = s.lr_max_diff.is_some();
    right_packed.fill(u32::MAX);
    let order = (0..LANES).flat_map(|phase| (dmin + phase..w).step_by(LANES));
    for x in order {
        let base = w - 1 - x + dmin;
        let sp = &acc[x * stride..(x + 1) * stride];
        let mut mins = [u32::MAX; LANES];
        for k0 in (0..stride).step_by(LANES) {
            let p = packed(sp, k0);
            for i in 0..LANES {
                mins[i] = mins[i].min(p[i]);
            }
            if check {
                let r = &mut right_packed[base + k0..base + k0 + LANES];
                for i in 0..LANES {
                    r[i] = r[i].min(p[i]);
                }
            }
        }
        left_winner[x] = min_packed(&mins);
    }
    if check {
        for (xr, best) in right_best.iter_mut().enumerate() {
            let packed = right_packed[w - 1 - xr];
            *best = if packed >> 16 == u32::from(NO_MATCH) {
                -1
            } else {
                (packed & 0xFFFF) as i32
            };
        }
    }
    let keep = 100 - s.uniqueness_pct.min(100);
    for (x, o) in out.iter_mut().enumerate() {
        *o = INVALID;
        let valid = valid_at(x);
        if valid == 0 {
            continue;
        }
        let sp = &acc[x * stride..(x + 1) * stride];
        let winner = left_winner[x];
        let (min, best) = ((winner >> 16) as u16, (winner & 0xFFFF) as usize);
        if keep < 100 {
            // The runner-up away from the winner's immediate neighbours.
            let (lo, hi) = (best.saturating_sub(1), (best + 2).min(valid));
            let second = sp[..lo]
                .iter()
                .copied()
                .min()
                .unwrap_or(u16::MAX)
                .min(sp[hi..valid].iter().copied().min().unwrap_or(u16::MAX));
            if u32::from(second) * keep < u32::from(min) * 100 {
                continue;
            }
        }
        if let Some(max_diff) = s.lr_max_diff {
            let xr = x - dmin - best;
            let kr = right_best[xr];
            if kr < 0 || kr.abs_diff(best as i32) > max_diff {
                continue;
            }
        }
        let mut delta = 0.0f32;
        if best > 0 && best + 1 < valid {
            let (l, c, r) = (
                f32::from(sp[best - 1]),
                f32::from(sp[best]),
                f32::from(sp[best + 1]),
            );
            let denom = l + r - 2.0 * c;
            if denom > 0.0 {
                delta = ((l - r) / (2.0 * denom)).clamp(-0.5, 0.5);
            }
        }
        *o = (dmin + best) as f32 + delta;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stereo::census::census_transform;
    use image::GrayImage;
    use proptest::prelude::*;

    fn census_pair(pixels: &[u8], w: u32, h: u32, shift: u32) -> (CensusImage, CensusImage) {
        let wide = GrayImage::from_fn(w + shift, h, |x, y| {
            image::Luma([pixels[(y * (w + shift) + x) as usize % pixels.len()]])
        });
        let left = image::imageops::crop_imm(&wide, 0, 0, w, h).to_image();
        let right = image::imageops::crop_imm(&wide, shift, 0, w, h).to_image();
        (census_transform(&left, 5), census_transform(&right, 5))
    }

    proptest! {
        #[test]
        fn portable_and_detected_kernels_give_the_same_disparities(
            pixels in proptest::collection::vec(any::<u8>(), 64..400),
            shift in 0u32..9,
            min_disparity in 0usize..3,
            num_disparities in 1usize..37,
            paths in prop::sample::select(vec![Paths::Four, Paths::Five, Paths::Eight]),
            uniqueness_pct in prop::sample::select(vec![0u32, 15]),
            lr_max_diff in prop::sample::select(vec![None, Some(0u32), Some(2)]),
        ) {
            let (l, r) = census_pair(&pixels, 45, 7, shift);
            let s = SgmSettings {
                min_disparity,
                num_disparities,
                p1: 10,
                p2: 60,
                paths,
                uniqueness_pct,
                lr_max_diff,
                out_of_view_cost: 24,
            };
            let portable = sgm_disparity_with(Isa::Portable, &l, &r, &s);
            let detected = sgm_disparity_with(Isa::detect(), &l, &r, &s);
            // Bit-identical: the same integers, and the same f32 operations on them.
            prop_assert_eq!(
                portable.iter().map(|d| d.to_bits()).collect::<Vec<_>>(),
                detected.iter().map(|d| d.to_bits()).collect::<Vec<_>>()
            );
        }
    }

    #[test]
    fn five_paths_recover_a_uniform_shift_like_eight() {
        let pixels: Vec<u8> = (0u32..997)
            .map(|i| (i.wrapping_mul(2_654_435_761) >> 24) as u8)
            .collect();
        let (l, r) = census_pair(&pixels, 60, 20, 6);
        for paths in [Paths::Five, Paths::Eight] {
            let s = SgmSettings {
                min_disparity: 0,
                num_disparities: 20,
                p1: 10,
                p2: 60,
                paths,
                uniqueness_pct: 0,
                lr_max_diff: Some(1),
                out_of_view_cost: 24,
            };
            let d = sgm_disparity(&l, &r, &s);
            for y in 3..17 {
                for x in 26..57 {
                    let v = d[y * 60 + x];
                    // Sub-pixel parabola on an exact integer shift: within half a pixel.
                    assert!(
                        (v - 6.0).abs() < 0.5,
                        "{paths:?} ({x}, {y}): {v} (tolerance 0.5 px)"
                    );
                }
            }
        }
    }
}
