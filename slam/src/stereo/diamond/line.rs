//! The one-row (dy = 0) diamond search of [`super`] with its candidate costs specialised: a
//! [`Probe`] fixes the reference pixel's block once (its entering and leaving rows preloaded for
//! SSE2), so a candidate d only offsets the other image's block by d. Same points in the same
//! order as the 2D search: LDSP {c + 2, c − 2}, SDSP {c + 1, c − 1}.

use super::super::candidate::PixelCost;
use super::super::checks::Minimum;
use super::super::cost::{pixel_cost, row_cost, FixedRows};
use super::table::Searcher;
use super::Window;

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

impl Searcher {
    /// [`Searcher::run`] for a window of one row (dy = 0).
    pub(super) fn run_line<const SQ: bool, const R: bool>(
        &mut self,
        win: Window,
        starts: &[(i32, i32)],
        stamp: u32,
        probe: &Probe<SQ, R>,
    ) -> Minimum {
        self.visited.clear();
        let start = self.best_start::<SQ, R, true>(win, starts, stamp, probe);
        self.resume::<SQ, R, true>(win, start, stamp, probe)
    }

    /// The cheapest start (first of equals) and its cost; the window centre with no start.
    #[inline(always)]
    fn best_start<const SQ: bool, const R: bool, const T: bool>(
        &mut self,
        win: Window,
        starts: &[(i32, i32)],
        stamp: u32,
        probe: &Probe<SQ, R>,
    ) -> (i32, u32) {
        let mut c = (win.d_lo + win.d_hi) / 2;
        let mut vc = u32::MAX;
        for &(d, _) in starts {
            let v = self.get_line::<SQ, R, T>(probe, d, stamp);
            if v < vc {
                (c, vc) = (d, v);
            }
        }
        if vc == u32::MAX {
            vc = self.get_line::<SQ, R, T>(probe, c, stamp);
        }
        (c, vc)
    }

    /// Whether the one-row search from `starts` keeps `d` as its centre after the first LDSP
    /// step: its result is then within ±1 of `d` whatever the SDSP finds. `Err` gives the centre
    /// to [`Searcher::resume`] from otherwise (the LDSP points already costed are in the table).
    /// Visited candidates are not recorded (see `T` of [`Searcher::resume`]).
    pub(super) fn converges_on<const SQ: bool, const R: bool>(
        &mut self,
        win: Window,
        starts: &[(i32, i32)],
        stamp: u32,
        d: i32,
        probe: &Probe<SQ, R>,
    ) -> Result<(), (i32, u32)> {
        let (c, vc) = self.best_start::<SQ, R, false>(win, starts, stamp, probe);
        if c != d {
            return Err((c, vc));
        }
        for p in [d + 2, d - 2] {
            if p >= win.d_lo && p < win.d_hi && self.get_line::<SQ, R, false>(probe, p, stamp) < vc
            {
                return Err((c, vc));
            }
        }
        Ok(())
    }

    /// The one-row search from the centre `(c, vc)` on: LDSP steps, SDSP, sides, second best.
    /// `T = false` (the left–right check, which only needs `d`): the visited candidates are not
    /// recorded and `second` is `u32::MAX` — the same costs are computed and tabled.
    #[inline(always)]
    pub(super) fn resume<const SQ: bool, const R: bool, const T: bool>(
        &mut self,
        win: Window,
        (mut c, mut vc): (i32, u32),
        stamp: u32,
        probe: &Probe<SQ, R>,
    ) -> Minimum {
        let (lo, hi) = (win.d_lo, win.d_hi);
        for _ in 0..(hi - lo + 8) {
            let mut best = (c, vc);
            if c + 2 < hi {
                let v = self.get_line::<SQ, R, T>(probe, c + 2, stamp);
                if v < best.1 {
                    best = (c + 2, v);
                }
            }
            if c - 2 >= lo {
                let v = self.get_line::<SQ, R, T>(probe, c - 2, stamp);
                if v < best.1 {
                    best = (c - 2, v);
                }
            }
            if best.0 == c {
                break;
            }
            (c, vc) = best;
        }
        let vp = (c + 1 < hi).then(|| self.get_line::<SQ, R, T>(probe, c + 1, stamp));
        let vm = (c > lo).then(|| self.get_line::<SQ, R, T>(probe, c - 1, stamp));
        let mut best = (c, vc);
        if let Some(v) = vp.filter(|&v| v < best.1) {
            best = (c + 1, v);
        }
        if let Some(v) = vm.filter(|&v| v < best.1) {
            best = (c - 1, v);
        }
        let (d, cost) = best;
        let (cm, cp) = match d - c {
            0 => (vm, vp),
            1 => (
                Some(vc),
                (d + 1 < hi).then(|| self.get_line::<SQ, R, T>(probe, d + 1, stamp)),
            ),
            _ => (
                (d > lo).then(|| self.get_line::<SQ, R, T>(probe, d - 1, stamp)),
                Some(vc),
            ),
        };
        Minimum {
            d,
            dy: 0,
            cost,
            second: if T { self.second(d) } else { u32::MAX },
            cm,
            cp,
        }
    }
}
