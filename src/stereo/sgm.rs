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
    let isa = Isa::detect();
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
    let mut right_packed = vec![u32::MAX; w];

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
            dispatch!(isa, cost_row(left.row(y), &reversed, s, &mut cost));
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
                    dispatch!(isa, paths_row(&ctx, chunk * CHUNK_PX, out, out_min, acc))
                });
            dispatch!(isa, horizontal(&cost, nd, s.p1, s.p2, pass, &mut line, acc));
            std::mem::swap(&mut prev, &mut cur);
            std::mem::swap(&mut prev_min, &mut cur_min);
            if pass == Sweep::Up {
                let out = &mut disparity[y * w..(y + 1) * w];
                dispatch!(
                    isa,
                    winner_take_all(acc, s, &mut right_packed, &mut right_best, out)
                );
            }
        }
    }
    disparity
}

/// The instruction set the row kernels run with, detected once per call. The kernels are written
/// once (`#[inline(always)]`) and compiled twice: portable (SSE2 on x86-64) and, behind a token
/// that only exists when the CPU has them, with AVX2 and POPCNT, which doubles the vector width of
/// the path recursion and makes the census popcount one instruction. Both give the same integers.
#[derive(Clone, Copy)]
enum Isa {
    Portable,
    #[cfg(target_arch = "x86_64")]
    Avx2(avx2::Token),
}

impl Isa {
    fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        if let Some(token) = avx2::Token::detect() {
            return Self::Avx2(token);
        }
        Self::Portable
    }
}

macro_rules! dispatch {
    ($isa:expr, $f:ident ( $($arg:expr),* $(,)? )) => {
        match $isa {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2(_) => {
                // SAFETY: an `avx2::Token` exists only once the CPU has reported AVX2 and POPCNT.
                unsafe { avx2::$f($($arg),*) }
            }
            Isa::Portable => $f($($arg),*),
        }
    };
}
use dispatch;

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{RowContext, SgmSettings, Sweep};

    /// Proof that the CPU has AVX2 and POPCNT.
    #[derive(Clone, Copy)]
    pub(super) struct Token(());

    impl Token {
        pub(super) fn detect() -> Option<Self> {
            (std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("popcnt"))
                .then_some(Self(()))
        }
    }

    #[target_feature(enable = "avx2,popcnt")]
    pub(super) fn cost_row(left: &[u64], reversed: &[u64], s: &SgmSettings, out: &mut [u8]) {
        super::cost_row(left, reversed, s, out)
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
        acc: &[u16],
        s: &SgmSettings,
        right_packed: &mut [u32],
        right_best: &mut [i32],
        out: &mut [f32],
    ) {
        super::winner_take_all(acc, s, right_packed, right_best, out)
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Sweep {
    Down,
    Up,
}

/// C(x, k) for d = min_disparity + k: Hamming distance of left(x) and right(x - d). `reversed` is
/// the right row reversed, so the right codes for increasing d are contiguous.
#[inline(always)]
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

/// [`step`] for the three non-horizontal paths of one pixel at once, adding their sum to `acc` in
/// one pass (the volume row is the largest thing the sweep touches).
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
) -> [u16; 3] {
    let nd = cost.len();
    let e = nd + 2;
    let (o0, rest) = out[..3 * e].split_at_mut(e);
    let (o1, o2) = rest.split_at_mut(e);
    let (a, b, c) = (&prev[0][..e], &prev[1][..e], &prev[2][..e]);
    let acc = &mut acc[..nd];
    let jump = prev_min.map(|m| m.saturating_add(p2));
    let mut new_min = [SENTINEL; 3];
    let lane = |p: &[u16], d: usize, jump: u16, m: u16| -> u16 {
        let best = p[d + 1]
            .min(p[d].saturating_add(p1))
            .min(p[d + 2].saturating_add(p1))
            .min(jump);
        u16::from(cost[d]) + (best - m)
    };
    for d in 0..nd {
        let v0 = lane(a, d, jump[0], prev_min[0]);
        let v1 = lane(b, d, jump[1], prev_min[1]);
        let v2 = lane(c, d, jump[2], prev_min[2]);
        o0[d + 1] = v0;
        o1[d + 1] = v1;
        o2[d + 1] = v2;
        acc[d] = acc[d].saturating_add(v0.saturating_add(v1).saturating_add(v2));
        new_min[0] = new_min[0].min(v0);
        new_min[1] = new_min[1].min(v1);
        new_min[2] = new_min[2].min(v2);
    }
    for o in [o0, o1, o2] {
        o[0] = SENTINEL;
        o[nd + 1] = SENTINEL;
    }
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
                *out_min = step3([pv, pa, pb], [mv, ma, mb], cost, self.p1, self.p2, out, acc);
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

/// Winner-take-all on one row's final S for the left image (with uniqueness, sub-pixel parabola
/// and the left-right check against the right image's own winners, read from the same S).
#[inline(always)]
fn winner_take_all(
    acc: &[u16],
    s: &SgmSettings,
    right_packed: &mut [u32],
    right_best: &mut [i32],
    out: &mut [f32],
) {
    let (nd, dmin, w) = (s.num_disparities, s.min_disparity, out.len());
    if s.lr_max_diff.is_some() {
        // Right pixel xr matches left pixel xr + d: min over d of S(xr + d, d). Visiting the left
        // pixels in order, the right pixels x - d for increasing d are contiguous in a reversed
        // array; packing (S << 16 | k) makes the running min carry its argmin (ties to small k).
        right_packed.fill(u32::MAX);
        for x in dmin..w {
            let valid = (x - dmin + 1).min(nd);
            let base = w - 1 - x + dmin;
            let sp = &acc[x * nd..x * nd + valid];
            for (k, (r, &v)) in right_packed[base..base + valid].iter_mut().zip(sp).enumerate() {
                *r = (*r).min(u32::from(v) << 16 | k as u32);
            }
        }
        for (xr, best) in right_best.iter_mut().enumerate() {
            let packed = right_packed[w - 1 - xr];
            *best = if packed == u32::MAX {
                -1
            } else {
                (packed & 0xFFFF) as i32
            };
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
        let min = sp.iter().copied().min().unwrap_or(u16::MAX);
        let best = sp.iter().position(|&v| v == min).unwrap_or(0);
        // The runner-up away from the winner's immediate neighbours.
        let (lo, hi) = (best.saturating_sub(1), (best + 2).min(valid));
        let second = sp[..lo]
            .iter()
            .copied()
            .min()
            .unwrap_or(u16::MAX)
            .min(sp[hi..].iter().copied().min().unwrap_or(u16::MAX));
        if u32::from(second) * keep < u32::from(min) * 100 {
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
