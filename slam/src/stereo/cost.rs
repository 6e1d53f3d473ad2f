//! Block-matching cost functions, thesis Eq 4.117–4.119, for S×S blocks (S odd, radius r = S/2):
//! - SAD = Σ |p_l − p_r|                      (Eq 4.117)
//! - MAD = (1/S²) Σ |p_l − p_r|               (Eq 4.118)
//! - MSE = (1/S²) Σ (p_l − p_r)²              (Eq 4.119)
//!
//! The matchers work on the *raw* integer sums (Σ|·| for SAD and MAD, Σ(·)² for MSE): dividing by
//! the constant S² changes neither the arg-min, nor the uniqueness ratio, nor the sub-pixel
//! parabola vertex, so MAD selects exactly the same disparities as SAD; the normalized value of
//! the chosen match is reported by [`Cost::normalize`]. Raw sums fit in u32 for S ≤ 255.

/// Which cost function to minimise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cost {
    /// Sum of absolute differences (Eq 4.117).
    Sad,
    /// Mean absolute difference (Eq 4.118).
    Mad,
    /// Mean squared error (Eq 4.119).
    Mse,
}

impl Cost {
    /// True when the per-pixel term is squared (MSE).
    #[inline]
    pub fn squared(self) -> bool {
        matches!(self, Cost::Mse)
    }

    /// The cost as defined in the thesis from a raw integer sum over an S×S block.
    pub fn normalize(self, raw: u32, block: usize) -> f32 {
        match self {
            Cost::Sad => raw as f32,
            Cost::Mad | Cost::Mse => raw as f32 / (block * block) as f32,
        }
    }
}

/// Per-pixel term: |a − b| or (a − b)².
#[inline(always)]
pub(crate) fn pixel_cost<const SQ: bool>(a: u8, b: u8) -> u32 {
    let d = a.abs_diff(b) as u32;
    if SQ {
        d * d
    } else {
        d
    }
}

/// Raw cost between the left block centred at (xl, yl) and the right block centred at (xr, yr),
/// both images `width` wide, block radius `r`. Stops early ("partial distortion elimination")
/// once the partial sum reaches `limit`, returning that partial sum, a lower bound ≥ `limit`.
/// Callers guarantee both blocks lie inside the images.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn block_cost<const SQ: bool>(
    left: &[u8],
    right: &[u8],
    width: usize,
    (xl, yl): (usize, usize),
    (xr, yr): (usize, usize),
    r: usize,
    limit: u32,
) -> u32 {
    let s = 2 * r + 1;
    let mut sum = 0u32;
    for i in 0..s {
        let lo = (yl + i - r) * width + xl - r;
        let ro = (yr + i - r) * width + xr - r;
        let (lrow, rrow) = (&left[lo..lo + s], &right[ro..ro + s]);
        sum += lrow
            .iter()
            .zip(rrow)
            .map(|(&a, &b)| pixel_cost::<SQ>(a, b))
            .sum::<u32>();
        if sum >= limit {
            return sum;
        }
    }
    sum
}
