//! A [`Probe`]: the blocks of one reference pixel's candidates at dy = 0, fixed once (the entering
//! and leaving rows preloaded for SSE2), so that a candidate d only offsets the other image's
//! block by d. Used by the one-row search ([`super::line`]) and by the cost table
//! ([`super::table`]); a leaf of both.

use super::super::candidate::PixelCost;
use super::super::cost::{pixel_cost, row_cost, FixedRows};

/// The blocks of one reference pixel's candidates d (dy = 0) and their table column.
/// `R = false`: left block (x, y) against right block (x − d, y), table column x.
/// `R = true`: right block (x, y) against left block (x + d, y), table column x + d — the cost of
/// left pixel x + d at d, shared with the left searches (the block cost is symmetric).
pub(super) struct Probe<'a, const SQ: bool, const R: bool> {
    /// The reference image (fixed block) and the other one (block moved by d).
    fixed: &'a [u8],
    moving: &'a [u8],
    w: usize,
    s: usize,
    /// Reference pixel column.
    x: usize,
    /// Offset of the fixed block's top-left pixel; of the moving block's at d = 0.
    f_top: usize,
    m_top: isize,
    /// The fixed block's entering and leaving rows of the one-row-down update, preloaded.
    rows: Option<FixedRows>,
}

impl<'a, const SQ: bool, const R: bool> Probe<'a, SQ, R> {
    /// The probe of the reference pixel of `pc` (whose `right_ref` must equal `R`).
    #[inline]
    pub(super) fn new(pc: &PixelCost<'a, SQ>) -> Self {
        debug_assert_eq!(pc.right_ref, R);
        let (fixed, moving) = if R { (pc.rd, pc.ld) } else { (pc.ld, pc.rd) };
        let top = (pc.y - pc.r) * pc.w + pc.x - pc.r;
        let s = 2 * pc.r + 1;
        // The row above the block (leaving) does not exist on the first row: no preload there
        // (no cost of the row above to update either).
        let rows = (top >= pc.w)
            .then(|| FixedRows::new(fixed, top + (s - 1) * pc.w, top - pc.w, s))
            .flatten();
        Probe {
            rows,
            fixed,
            moving,
            w: pc.w,
            s: 2 * pc.r + 1,
            x: pc.x,
            f_top: top,
            m_top: top as isize,
        }
    }

    /// Table column of candidate d.
    #[inline(always)]
    pub(super) fn column(&self, d: i32) -> usize {
        if R {
            (self.x as isize + d as isize) as usize
        } else {
            self.x
        }
    }

    /// Offset of the moving block's top-left pixel at candidate d.
    #[inline(always)]
    fn moving_top(&self, d: i32) -> usize {
        if R {
            (self.m_top + d as isize) as usize
        } else {
            (self.m_top - d as isize) as usize
        }
    }

    /// Full block cost of candidate d.
    #[inline]
    pub(super) fn block(&self, d: i32) -> u32 {
        let (mut f, mut m) = (self.f_top, self.moving_top(d));
        let mut sum = 0;
        for _ in 0..self.s {
            sum += row_cost::<SQ>(self.fixed, self.moving, f, m, self.s);
            f += self.w;
            m += self.w;
        }
        sum
    }

    /// Exact cost from the exact cost `prev` of candidate d at the pixel above: the block's last
    /// row enters, the row above it leaves (integer arithmetic, equal to [`Probe::block`]).
    #[inline(always)]
    pub(super) fn down(&self, prev: u32, d: i32) -> u32 {
        let (w, s) = (self.w, self.s);
        let m = self.moving_top(d);
        if let Some(delta) = self
            .rows
            .and_then(|rows| rows.delta::<SQ>(self.moving, m + (s - 1) * w, m - w))
        {
            return prev.wrapping_add(delta);
        }
        let add = row_cost::<SQ>(
            self.fixed,
            self.moving,
            self.f_top + (s - 1) * w,
            m + (s - 1) * w,
            s,
        );
        let sub = row_cost::<SQ>(self.fixed, self.moving, self.f_top - w, m - w, s);
        prev + add - sub
    }

    /// Exact cost from the exact cost `prev` of the same candidate at table column − 1 (both
    /// blocks one column left): the new right column enters, the old left one leaves.
    #[inline]
    pub(super) fn shift(&self, prev: u32, d: i32) -> u32 {
        let (w, s) = (self.w, self.s);
        let m = self.moving_top(d);
        let column = |f: usize, m: usize| -> u32 {
            (0..s)
                .map(|i| pixel_cost::<SQ>(self.fixed[f + i * w], self.moving[m + i * w]))
                .sum()
        };
        prev + column(self.f_top + s - 1, m + s - 1) - column(self.f_top - 1, m - 1)
    }

    /// Whether the column update is cheaper than a full block (see [`PixelCost::shift_pays`]).
    #[inline(always)]
    pub(super) fn shift_pays(&self) -> bool {
        !cfg!(target_arch = "x86_64") || self.s > 16
    }
}
