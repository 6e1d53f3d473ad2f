//! Exhaustive block matching with incremental box sums (thesis §4.3.3, Eq 4.117–4.119).
//!
//! Every disparity of the range is scored for every pixel, at O(1) per (pixel, disparity)
//! whatever the block size S: per disparity, a running *column* sum over the S rows of the block
//! is moved down one row at a time (one per-pixel cost added for the entering row, one removed
//! for the leaving row), and the block cost of a row of pixels is a running *horizontal* sum of S
//! column sums (one added, one removed per step along the row). Left–right consistency is free:
//! the right pixel xr's cost at disparity d is the left cost of pixel xr + d, already in the row's
//! cost table. The checks and sub-pixel refinement are those of [`super::block_match`].

use super::checks::{refine, second_best, Minimum, Texture};
use super::cost::pixel_cost;
use super::disparity::{BlockMatchConfig, Disparity, Geometry};
use super::lane::{fits_u16, Lane};
use crate::image::GrayImage;

/// Moves the running column sums one row down: adds the per-pixel costs of the new image row
/// (`ln`, `rn`) and removes those of the row leaving the block (`lo`, `ro`); `None` for the old
/// row during initialisation. Column sums are laid out `[column][k]` with `d = dmax − 1 − k`, so
/// that the right pixels of one column are contiguous (`x − dmax + 1 + k`).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn update_columns<const SQ: bool, L: Lane>(
    colsum: &mut [L],
    (ln, rn): (&[u8], &[u8]),
    old: Option<(&[u8], &[u8])>,
    c_lo: usize,
    c_hi: usize,
    nd: usize,
    dmax: i32,
) {
    for c in c_lo..c_hi {
        let r0 = (c as i64 - dmax as i64 + 1) as usize;
        let cs = &mut colsum[(c - c_lo) * nd..(c - c_lo + 1) * nd];
        let (a, rs) = (ln[c], &rn[r0..r0 + nd]);
        match old {
            Some((lo, ro)) => {
                let (b, os) = (lo[c], &ro[r0..r0 + nd]);
                for ((s, &x), &y) in cs.iter_mut().zip(rs).zip(os) {
                    *s = *s + L::from_cost(pixel_cost::<SQ>(a, x))
                        - L::from_cost(pixel_cost::<SQ>(b, y));
                }
            }
            None => {
                for (s, &x) in cs.iter_mut().zip(rs) {
                    *s += L::from_cost(pixel_cost::<SQ>(a, x));
                }
            }
        }
    }
}

/// Exhaustive search over the evaluable rectangle of `g`; fills `out`. On x86-64 CPUs with
/// AVX2 the same code is compiled a second time for AVX2 (8 lanes instead of SSE2's 4) and
/// chosen at run time; it is integer arithmetic only, so both give the same output
/// (`exhaustive_tests`).
pub(crate) fn exhaustive<const SQ: bool>(
    left: &GrayImage,
    right: &GrayImage,
    cfg: &BlockMatchConfig,
    g: &Geometry,
    tex: &Texture,
    out: &mut Disparity,
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        unsafe { exhaustive_avx2::<SQ>(left, right, cfg, g, tex, out) };
        return;
    }
    exhaustive_body::<SQ>(left, right, cfg, g, tex, out);
}

/// [`exhaustive_body`] compiled for AVX2.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn exhaustive_avx2<const SQ: bool>(
    left: &GrayImage,
    right: &GrayImage,
    cfg: &BlockMatchConfig,
    g: &Geometry,
    tex: &Texture,
    out: &mut Disparity,
) {
    exhaustive_body::<SQ>(left, right, cfg, g, tex, out);
}

/// The exhaustive search itself (inlined into each instruction-set variant), in `u16` lanes
/// where the sums fit ([`super::lane`]).
#[inline(always)]
pub(crate) fn exhaustive_body<const SQ: bool>(
    left: &GrayImage,
    right: &GrayImage,
    cfg: &BlockMatchConfig,
    g: &Geometry,
    tex: &Texture,
    out: &mut Disparity,
) {
    if fits_u16(cfg.block, SQ) {
        exhaustive_lanes::<SQ, u16>(left, right, cfg, g, tex, out);
    } else {
        exhaustive_lanes::<SQ, u32>(left, right, cfg, g, tex, out);
    }
}

/// [`exhaustive_body`] with the running sums in lane `L`.
#[inline(always)]
pub(crate) fn exhaustive_lanes<const SQ: bool, L: Lane>(
    left: &GrayImage,
    right: &GrayImage,
    cfg: &BlockMatchConfig,
    g: &Geometry,
    tex: &Texture,
    out: &mut Disparity,
) {
    let nd = (g.dmax - g.dmin) as usize;
    let r = g.r;
    let (c_lo, c_hi) = (g.x_lo - r, g.x_hi + r);
    let ncols = g.x_hi - g.x_lo;
    let mut colsum = vec![L::default(); (c_hi - c_lo) * nd];
    let mut rowcost = vec![L::default(); ncols * nd];
    let mut right_best: Vec<i32> = vec![0; g.w];
    let mut right_keys: Vec<u32> = vec![u32::MAX; g.w];
    let key_bits = packed_key_bits(nd, cfg.block, SQ);
    let (ld, rd) = (left.data(), right.data());
    let row = |y: usize| y * g.w..(y + 1) * g.w;
    for yy in g.y_lo - r..=g.y_lo + r {
        let new = (&ld[row(yy)], &rd[row(yy)]);
        update_columns::<SQ, L>(&mut colsum, new, None, c_lo, c_hi, nd, g.dmax);
    }
    for y in g.y_lo..g.y_hi {
        if y > g.y_lo {
            let (yn, yo) = (y + r, y - r - 1);
            let new = (&ld[row(yn)], &rd[row(yn)]);
            let old = (&ld[row(yo)], &rd[row(yo)]);
            update_columns::<SQ, L>(&mut colsum, new, Some(old), c_lo, c_hi, nd, g.dmax);
        }
        // Horizontal running sums: rowcost[x] = Σ_{c = x−r}^{x+r} colsum[c].
        let (first, rest) = rowcost.split_at_mut(nd);
        first.fill(L::default());
        for c in 0..2 * r + 1 {
            for (a, &b) in first.iter_mut().zip(&colsum[c * nd..(c + 1) * nd]) {
                *a += b;
            }
        }
        let mut prev: &[L] = first;
        for (i, cur) in rest.chunks_exact_mut(nd).enumerate() {
            // Output column x = x_lo + i + 1 adds column x + r and drops x − r − 1.
            let add = &colsum[(i + 2 * r + 1) * nd..(i + 2 * r + 2) * nd];
            let sub = &colsum[i * nd..(i + 1) * nd];
            for ((c, &p), (&a, &s)) in cur.iter_mut().zip(prev).zip(add.iter().zip(sub)) {
                *c = p + a - s;
            }
            prev = cur;
        }
        out.evaluations += (ncols * nd) as u64;
        if cfg.lr_check {
            right_minima(&rowcost, nd, g, key_bits, &mut right_keys, &mut right_best);
        }
        for x in g.x_lo..g.x_hi {
            if !tex.ok(x, y, r) {
                continue;
            }
            let costs = &rowcost[(x - g.x_lo) * nd..(x - g.x_lo + 1) * nd];
            let (kb, cb) = argmin(costs);
            let second = second_best(costs, kb);
            let d = g.dmax - 1 - kb as i32;
            let cm = costs.get(kb + 1).map(|&c| c.into());
            let cp = kb.checked_sub(1).map(|k| costs[k].into());
            let m = Minimum {
                d,
                dy: 0,
                cost: cb,
                second,
                cm,
                cp,
            };
            let Some(value) = refine(cfg, &m) else {
                continue;
            };
            if cfg.lr_check && (right_best[(x as i64 - d as i64) as usize] - d).abs() > 1 {
                continue;
            }
            let i = y * g.w + x;
            out.values[i] = value;
            out.valid[i] = true;
            out.cost[i] = cfg.cost.normalize(cb, cfg.block);
        }
    }
}

/// Index and value of the first minimum: the minimum by a vectorisable reduction, then its first
/// position (the same pair as a scan keeping the first strictly smaller cost).
#[inline(always)]
fn argmin<L: Lane>(costs: &[L]) -> (usize, u32) {
    match costs.iter().copied().min() {
        Some(m) => (costs.iter().position(|&c| c == m).unwrap_or(0), m.into()),
        None => (0, u32::MAX),
    }
}

/// Bits for the disparity index in a packed `cost << bits | index` key, or `None` when the
/// largest block cost (S² · 255, squared for MSE) does not leave room for them in a `u32`.
fn packed_key_bits(nd: usize, block: usize, sq: bool) -> Option<u32> {
    let bits = usize::BITS - nd.saturating_sub(1).leading_zeros();
    let px = if sq { 255u64 * 255 } else { 255 };
    let max_cost = (block as u64).pow(2) * px;
    (u64::from(bits) < 32 && max_cost < 1u64 << (32 - bits)).then_some(bits)
}

/// Left–right check data of one row: for every right pixel xr, the disparity d of the smallest
/// cost over the left pixels x = xr + d of the row, ties going to the smallest d. The right
/// pixel's cost at d is the left cost of xr + d, already in `rowcost` (layout `[x][k]`,
/// d = dmax − 1 − k), so the right pixels of one left pixel are contiguous.
///
/// With `key_bits`, (cost, d − dmin) is packed into one `u32` whose minimum is the
/// lexicographic minimum (the same winner as comparing cost, then d), and a row update is a
/// branch-free, vectorisable `min`; otherwise the pairs are compared one by one.
#[inline(always)]
fn right_minima<L: Lane>(
    rowcost: &[L],
    nd: usize,
    g: &Geometry,
    key_bits: Option<u32>,
    keys: &mut [u32],
    right_d: &mut [i32],
) {
    let base = |i: usize| (g.x_lo as i64 + i as i64 - g.dmax as i64 + 1) as usize;
    match key_bits {
        Some(bits) => {
            keys.fill(u32::MAX);
            let tags: Vec<u32> = (0..nd).map(|k| (nd - 1 - k) as u32).collect();
            for (i, costs) in rowcost.chunks_exact(nd).enumerate() {
                let b = base(i);
                for ((s, &c), &t) in keys[b..b + nd].iter_mut().zip(costs).zip(&tags) {
                    *s = (*s).min((c.into() << bits) | t);
                }
            }
            let mask = (1u32 << bits) - 1;
            for (d, &k) in right_d.iter_mut().zip(keys.iter()) {
                *d = g.dmin + (k & mask) as i32;
            }
        }
        None => {
            let mut best: Vec<(u32, i32)> = vec![(u32::MAX, 0); right_d.len()];
            for (i, costs) in rowcost.chunks_exact(nd).enumerate() {
                let b = base(i);
                for (k, &c) in costs.iter().enumerate() {
                    let c: u32 = c.into();
                    let d = g.dmax - 1 - k as i32;
                    let slot = &mut best[b + k];
                    if c < slot.0 || (c == slot.0 && d < slot.1) {
                        *slot = (c, d);
                    }
                }
            }
            for (d, b) in right_d.iter_mut().zip(best) {
                *d = b.1;
            }
        }
    }
}

#[cfg(test)]
#[path = "exhaustive_tests.rs"]
mod tests;
