//! The integer lane of the exhaustive search's running cost sums: `u16` when every partial sum
//! of a block fits in 16 bits (SAD / MAD with S ≤ 15: twice the SIMD lanes of `u32`), `u32`
//! otherwise. The sums are exact integers either way, so the lane never changes a result.

use std::ops::{Add, AddAssign, Sub};

/// An unsigned cost lane.
pub(crate) trait Lane:
    Copy + Ord + Default + Add<Output = Self> + Sub<Output = Self> + AddAssign + Into<u32>
{
    /// `c` in this lane (the caller guarantees it fits).
    fn from_cost(c: u32) -> Self;
}

impl Lane for u16 {
    #[inline(always)]
    fn from_cost(c: u32) -> Self {
        c as u16
    }
}

impl Lane for u32 {
    #[inline(always)]
    fn from_cost(c: u32) -> Self {
        c
    }
}

/// True when the running sums of an S×S block of absolute differences fit in `u16`: a column
/// sum plus an entering pixel is at most (S + 1)·255, a block sum plus an entering column at
/// most S(S + 1)·255.
pub(crate) fn fits_u16(block: usize, squared: bool) -> bool {
    !squared && 255 * block * (block + 1) <= u16::MAX as usize
}
