//! Semi-global matching (Hirschmueller 2008) on census costs, with winner-take-all, a uniqueness
//! ratio, a left-right check and sub-pixel parabola refinement.
//!
//! Along each path direction r the aggregated cost is the recursion
//! `L_r(p, d) = C(p, d) + min(L_r(p-r, d), L_r(p-r, d-1) + P1, L_r(p-r, d+1) + P1,
//! min_k L_r(p-r, k) + P2) - min_k L_r(p-r, k)`, and `S(p, d) = sum_r L_r(p, d)`. Each `L_r` stays
//! below `C_max + P2`, so u16 holds the sum of eight paths for the penalties the parameters allow.
//!
//! Two sweeps: top to bottom (left-to-right, down, and with eight paths the two downward diagonals)
//! writes S into a u16 volume; bottom to top adds the four mirrored paths, after which a row's S is
//! final and the winner-take-all for both images runs on it at once. Costs are recomputed per row
//! from the census codes instead of being stored. Inside a row the non-horizontal paths only read
//! the previous row, so they run in parallel over chunks of columns; the disparity loop is the
//! innermost, contiguous, and vectorises.

use super::census::CensusImage;
use rayon::prelude::*;

/// Which aggregation paths are used.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Paths {
    /// Horizontal and vertical, both ways.
    Four,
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
/// Columns per parallel task in the row sweeps.
const CHUNK_PX: usize = 64;

/// Disparity of every pixel of the left image (row-major), [`INVALID`] where the checks fail.
pub fn sgm_disparity(left: &CensusImage, right: &CensusImage, s: &SgmSettings) -> Vec<f32> {
    let (w, h, nd) = (left.width, left.height, s.num_disparities);
    let mut disparity = vec![INVALID; w * h];
    if w == 0 || h == 0 || nd == 0 {
        return disparity;
    }
    let e = nd + 2;
    let lanes = match s.paths {
        Paths::Four => 1,
        Paths::Eight => 3,
    };
    let mut volume = vec![0u16; w * h * nd];
    let mut cost = vec![0u8; w * nd];
    let mut reversed = vec![0u64; w];
    let mut prev = vec![0u16; w * lanes * e];
    let mut cur = vec![0u16; w * lanes * e];
    let mut prev_min = vec![[0u16; 3]; w];
    let mut cur_min = vec![[0u16; 3]; w];
    let mut line = vec![0u16; 2 * e];
    let zeros = vec![0u16; e];
    let mut right_best = vec![-1i32; w];

    for pass in [Sweep::Down, Sweep::Up] {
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
            cost_row(left.row(y), &reversed, s, &mut cost);
            let acc = &mut volume[y * w * nd..(y + 1) * w * nd];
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
            };
            cur.par_chunks_mut(CHUNK_PX * lanes * e)
                .zip(cur_min.par_chunks_mut(CHUNK_PX))
                .zip(acc.par_chunks_mut(CHUNK_PX * nd))
                .enumerate()
                .for_each(|(chunk, ((out, out_min), acc))| {
                    ctx.paths_from_previous_row(chunk * CHUNK_PX, out, out_min, acc)
                });
            horizontal(&cost, nd, s.p1, s.p2, pass, &mut line, acc);
            std::mem::swap(&mut prev, &mut cur);
            std::mem::swap(&mut prev_min, &mut cur_min);
            if pass == Sweep::Up {
                winner_take_all(acc, s, &mut right_best, &mut disparity[y * w..(y + 1) * w]);
            }
        }
    }
    disparity
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Sweep {
    Down,
    Up,
}

/// C(x, k) for d = min_disparity + k: Hamming distance of left(x) and right(x - d). `reversed` is
/// the right row reversed, so the right codes for increasing d are contiguous.
fn cost_row(left: &[u64], reversed: &[u64], s: &SgmSettings, out: &mut [u8]) {
    let (w, nd, dmin) = (left.len(), s.num_disparities, s.min_disparity);
    for (x, (o, &code)) in out.chunks_exact_mut(nd).zip(left).enumerate() {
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

/// One step of the path recursion: `out` (sentinel, L(p, 0..nd), sentinel) from `prev` (the same
/// layout at p - r) and its minimum; adds L into `acc` and returns min_d L(p, d).
#[inline(always)]
fn step(prev: &[u16], prev_min: u16, cost: &[u8], p1: u16, p2: u16, out: &mut [u16], acc: &mut [u16]) -> u16 {
    let nd = cost.len();
    let (prev, out, acc) = (&prev[..nd + 2], &mut out[..nd + 2], &mut acc[..nd]);
    let jump = prev_min.saturating_add(p2);
    let mut new_min = SENTINEL;
    for d in 0..nd {
        let best = prev[d + 1]
            .min(prev[d].saturating_add(p1))
            .min(prev[d + 2].saturating_add(p1))
            .min(jump);
        let v = u16::from(cost[d]) + (best - prev_min);
        out[d + 1] = v;
        acc[d] = acc[d].saturating_add(v);
        new_min = new_min.min(v);
    }
    out[0] = SENTINEL;
    out[nd + 1] = SENTINEL;
    new_min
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
}

impl RowContext<'_> {
    /// The vertical path (lane 0) and with eight paths the two diagonals (lanes 1: from x - 1,
    /// 2: from x + 1) of the columns starting at `x0`. A missing predecessor (first row, image side)
    /// reads as zeros, which makes L = C there.
    fn paths_from_previous_row(&self, x0: usize, out: &mut [u16], out_min: &mut [[u16; 3]], acc: &mut [u16]) {
        let (nd, e, lanes) = (self.nd, self.nd + 2, self.lanes);
        for (lx, (out, out_min)) in out.chunks_exact_mut(lanes * e).zip(out_min.iter_mut()).enumerate() {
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
            out_min[0] = step(pv, mv, cost, self.p1, self.p2, &mut out[..e], acc);
            if lanes == 3 {
                let (pa, ma) = lane(x.checked_sub(1), 1);
                out_min[1] = step(pa, ma, cost, self.p1, self.p2, &mut out[e..2 * e], acc);
                let (pb, mb) = lane(Some(x + 1), 2);
                out_min[2] = step(pb, mb, cost, self.p1, self.p2, &mut out[2 * e..3 * e], acc);
            }
        }
    }
}

/// The horizontal path of one row: left to right on the way down, right to left on the way up.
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

/// Winner-take-all on one row's final S for the left image (with uniqueness, sub-pixel parabola
/// and the left-right check against the right image's own winners, read from the same S).
fn winner_take_all(acc: &[u16], s: &SgmSettings, right_best: &mut [i32], out: &mut [f32]) {
    let (nd, dmin, w) = (s.num_disparities, s.min_disparity, out.len());
    if s.lr_max_diff.is_some() {
        // Right pixel xr matches left pixel xr + d: S(xr + d, d).
        for (xr, best) in right_best.iter_mut().enumerate() {
            let mut min = u16::MAX;
            *best = -1;
            for k in 0..nd {
                let x = xr + dmin + k;
                if x >= w {
                    break;
                }
                let v = acc[x * nd + k];
                if v < min {
                    min = v;
                    *best = k as i32;
                }
            }
        }
    }
    let keep = 100 - s.uniqueness_pct.min(100);
    for (x, o) in out.iter_mut().enumerate() {
        *o = INVALID;
        let valid = if x >= dmin { (x - dmin + 1).min(nd) } else { 0 };
        if valid == 0 {
            continue;
        }
        let sp = &acc[x * nd..x * nd + valid];
        let (mut best, mut min) = (0usize, u16::MAX);
        for (k, &v) in sp.iter().enumerate() {
            if v < min {
                min = v;
                best = k;
            }
        }
        let unique = sp
            .iter()
            .enumerate()
            .all(|(k, &v)| k.abs_diff(best) <= 1 || u32::from(v) * keep >= u32::from(min) * 100);
        if !unique {
            continue;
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
            let (l, c, r) = (f32::from(sp[best - 1]), f32::from(sp[best]), f32::from(sp[best + 1]));
            let denom = l + r - 2.0 * c;
            if denom > 0.0 {
                delta = ((l - r) / (2.0 * denom)).clamp(-0.5, 0.5);
            }
        }
        *o = (dmin + best) as f32 + delta;
    }
}
