//! The per-pixel checks and the sub-pixel step shared by both block-matching searches (thesis
//! §4.3.3; see [`super::block_match`] for the full list):
//! - texture: the block sum of `|L(x+1,y) − L(x−1,y)|` (running sums) must reach
//!   `min_texture · S²`;
//! - range and uniqueness: the minimum d must not lie on the first or last disparity, and the best
//!   cost C2 at least 2 disparities away must satisfy `C2 > (1 + uniqueness) · C1 +
//!   uniqueness_floor · S²`;
//! - sub-pixel: the parabola through the costs at d − 1, d, d + 1 has its vertex at
//!   `d* = d + (C₋ − C₊) / (2 (C₋ − 2C + C₊))`, clamped to ±0.5.

use super::disparity::BlockMatchConfig;
use crate::image::GrayImage;

/// Which blocks are textured enough: one bit per pixel (block centre), from running sums of
/// the horizontal gradient magnitude (a column sum over the S rows moved down one row at a
/// time, and a horizontal sum of S column sums moved along the row) — exact integer block
/// sums, a bit set where the sum reaches the threshold. The bitset (w·h / 8 bytes) stays small
/// enough to be cache- and allocator-friendly.
pub(crate) struct Texture {
    bits: Vec<u64>,
    w: usize,
}

impl Texture {
    pub(crate) fn new(img: &GrayImage, block: usize, min_texture: f32) -> Self {
        let (w, h) = (img.width(), img.height());
        let r = block / 2;
        let threshold = (min_texture.max(0.0) as f64 * (block * block) as f64).ceil() as u32;
        let mut bits = vec![0u64; (w * h).div_ceil(64)];
        let mut colsum = vec![0u32; w];
        if w >= block {
            for y in 0..h {
                // Column sums over rows y − 2r ..= y of the gradient |L(x+1) − L(x−1)| at
                // columns 1 ..= w − 2: row y enters, row y − 2r − 1 leaves.
                let a = img.row(y);
                let inner = &mut colsum[1..w - 1];
                let enter = a[2..].iter().zip(&a[..w - 2]);
                if y > 2 * r {
                    let o = img.row(y - block);
                    let leave = o[2..].iter().zip(&o[..w - 2]);
                    for (c, ((&a2, &a0), (&o2, &o0))) in inner.iter_mut().zip(enter.zip(leave)) {
                        *c = *c + a2.abs_diff(a0) as u32 - o2.abs_diff(o0) as u32;
                    }
                } else {
                    for (c, (&a2, &a0)) in inner.iter_mut().zip(enter) {
                        *c += a2.abs_diff(a0) as u32;
                    }
                }
                if y < 2 * r {
                    continue;
                }
                // Horizontal sums of `block` column sums, centre xc = r ..< w − r.
                let base = (y - r) * w + r;
                let mut sum: u32 = colsum[..block].iter().sum();
                // Bits base ..< base + w − 2r, one 64-bit word at a time (the first word may
                // hold the previous row's last bits).
                let (mut i, mut word) = (base, bits[base / 64]);
                let mut mark = |sum: u32| {
                    word |= ((sum >= threshold) as u64) << (i % 64);
                    i += 1;
                    if i % 64 == 0 {
                        bits[i / 64 - 1] = word;
                        word = 0;
                    }
                };
                for (&a, &o) in colsum[block..].iter().zip(&colsum[..w - block]) {
                    mark(sum);
                    sum = sum + a - o;
                }
                mark(sum);
                if i % 64 != 0 {
                    bits[i / 64] = word;
                }
            }
        }
        Texture { bits, w }
    }

    /// Whether the block centred at (x, y), radius r (the radius it was built with), is
    /// textured enough.
    #[inline]
    pub fn ok(&self, x: usize, y: usize, _r: usize) -> bool {
        let i = y * self.w + x;
        self.bits[i / 64] >> (i % 64) & 1 != 0
    }
}

/// The raw cost a second minimum must exceed for the best cost `c` to be unique.
#[inline]
pub(crate) fn uniqueness_bound(cfg: &BlockMatchConfig, c: u32) -> f64 {
    let floor = cfg.uniqueness_floor as f64 * (cfg.block * cfg.block) as f64;
    (1.0 + cfg.uniqueness as f64) * c as f64 + floor
}

/// The integer minimum (d, dy) of one pixel's search with what the checks need: its raw cost,
/// the best raw cost `second` at least 2 disparities away (`u32::MAX` if none) and the exact
/// costs `cm`/`cp` at d ∓ 1 (when evaluable).
#[derive(Clone, Copy)]
pub(crate) struct Minimum {
    pub d: i32,
    pub dy: i32,
    pub cost: u32,
    pub second: u32,
    pub cm: Option<u32>,
    pub cp: Option<u32>,
}

/// Range-edge and uniqueness checks (module docs, checks 2 and 3) of the minimum `m`.
#[inline]
pub(crate) fn accepted(cfg: &BlockMatchConfig, m: &Minimum) -> bool {
    m.d > cfg.min_disp
        && m.d < cfg.max_disp - 1
        && (m.second as f64) > uniqueness_bound(cfg, m.cost)
        && m.cm.is_some()
        && m.cp.is_some()
}

/// Uniqueness, range-edge and sub-pixel logic shared by both searches. Returns the refined
/// disparity, or `None` when rejected.
pub(crate) fn refine(cfg: &BlockMatchConfig, m: &Minimum) -> Option<f32> {
    if !accepted(cfg, m) {
        return None;
    }
    let (cm, cp) = (m.cm? as f64, m.cp? as f64);
    let c = m.cost as f64;
    let mut offset = 0.0;
    if cfg.subpixel {
        let denom = cm - 2.0 * c + cp;
        if denom > 0.0 {
            offset = (0.5 * (cm - cp) / denom).clamp(-0.5, 0.5);
        }
    }
    Some((m.d as f64 + offset) as f32)
}

/// The cheapest of `costs` at least 2 indices from `best` (`u32::MAX` if none): the second
/// minimum of the uniqueness check over a contiguous disparity range. The indices at least 2
/// away are the two slices `[0, best − 1)` and `[best + 2, len)`, each a vectorisable minimum.
#[inline(always)]
pub(crate) fn second_best<T: Copy + Ord + Into<u32>>(costs: &[T], best: usize) -> u32 {
    let lo = &costs[..best.saturating_sub(1).min(costs.len())];
    let hi = costs.get(best.saturating_add(2)..).unwrap_or(&[]);
    let m = |s: &[T]| s.iter().copied().min().map_or(u32::MAX, Into::into);
    m(lo).min(m(hi))
}
