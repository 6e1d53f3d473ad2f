//! The one-row (dy = 0) diamond search of [`super`] with its candidate costs specialised: a
//! [`Probe`] (in [`super::probe`]) fixes the reference pixel's block once (its entering and leaving rows preloaded for
//! SSE2), so a candidate d only offsets the other image's block by d. Same points in the same
//! order as the 2D search: LDSP {c + 2, c − 2}, SDSP {c + 1, c − 1}.

use super::super::checks::Minimum;
use super::probe::Probe;
use super::table::Searcher;
use super::Window;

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
