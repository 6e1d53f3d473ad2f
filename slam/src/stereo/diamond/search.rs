//! The diamond search proper (Zhu and Ma 2000; thesis §4.3.3, Figure 18): from the cheapest
//! start, large diamond (LDSP) steps until the centre is the cheapest point, then one small
//! diamond (SDSP) step, over the candidates (d, dy) of a [`Window`] — right pixel (x − d, y + dy).
//! A one-row window (dy = 0) has its own 1-D path visiting the same points in the same order.

use super::super::candidate::PixelCost;
use super::super::checks::Minimum;
use super::table::Searcher;
use super::Window;

/// LDSP vertices; those with dy ≠ 0 fall outside a band with `max_dy = 0`.
const LDSP: [(i32, i32); 8] = [
    (2, 0),
    (-2, 0),
    (0, 2),
    (0, -2),
    (1, 1),
    (1, -1),
    (-1, 1),
    (-1, -1),
];
/// SDSP vertices.
const SDSP: [(i32, i32); 4] = [(1, 0), (-1, 0), (0, 1), (0, -1)];

impl Searcher {
    /// One diamond search in `win` from the cheapest of `starts`; `at(p)` gives the blocks of
    /// candidate p, `stamp` is the row's stamp.
    pub(super) fn run<'a, const SQ: bool>(
        &mut self,
        win: Window,
        starts: &[(i32, i32)],
        stamp: u32,
        at: impl Fn((i32, i32)) -> PixelCost<'a, SQ>,
    ) -> Minimum {
        self.visited.clear();
        if win.dy_max == 0 {
            return self.run_1d(win, starts, stamp, at);
        }
        let ldsp: &[(i32, i32)] = if win.dy_max == 0 { &LDSP[..2] } else { &LDSP };
        let sdsp: &[(i32, i32)] = if win.dy_max == 0 { &SDSP[..2] } else { &SDSP };
        let mut centre = ((win.d_lo + win.d_hi) / 2, 0);
        let mut cost = u32::MAX;
        for &s in starts {
            let v = self.get(s, &at(s), stamp);
            if v < cost {
                centre = s;
                cost = v;
            }
        }
        if cost == u32::MAX {
            cost = self.get(centre, &at(centre), stamp);
        }
        // Large diamond until the centre is the minimum (bounded: the cost strictly decreases).
        for _ in 0..(win.d_hi - win.d_lo + 8) {
            let mut best = (centre, cost);
            for off in ldsp {
                let p = (centre.0 + off.0, centre.1 + off.1);
                if win.contains(p) {
                    let v = self.get(p, &at(p), stamp);
                    if v < best.1 {
                        best = (p, v);
                    }
                }
            }
            if best.0 == centre {
                break;
            }
            (centre, cost) = best;
        }
        // Small diamond once.
        let mut best = (centre, cost);
        for off in sdsp {
            let p = (centre.0 + off.0, centre.1 + off.1);
            if win.contains(p) {
                let v = self.get(p, &at(p), stamp);
                if v < best.1 {
                    best = (p, v);
                }
            }
        }
        let ((d, dy), cost) = best;
        let mut side = |p: (i32, i32)| win.contains(p).then(|| self.get(p, &at(p), stamp));
        let cm = side((d - 1, dy));
        let cp = side((d + 1, dy));
        Minimum {
            d,
            dy,
            cost,
            second: self.second(d),
            cm,
            cp,
        }
    }

    /// [`Searcher::run`] for a window of one row (dy = 0): the same pattern points in the same
    /// order — LDSP {c + 2, c − 2}, SDSP {c + 1, c − 1} — without the 2D bookkeeping.
    fn run_1d<'a, const SQ: bool>(
        &mut self,
        win: Window,
        starts: &[(i32, i32)],
        stamp: u32,
        at: impl Fn((i32, i32)) -> PixelCost<'a, SQ>,
    ) -> Minimum {
        let start = self.best_start(win, starts, stamp, &at);
        self.resume(win, start, stamp, at)
    }

    /// The cheapest start (first of equals) and its cost; the window centre with no start.
    fn best_start<'a, const SQ: bool>(
        &mut self,
        win: Window,
        starts: &[(i32, i32)],
        stamp: u32,
        at: &impl Fn((i32, i32)) -> PixelCost<'a, SQ>,
    ) -> (i32, u32) {
        let mut c = (win.d_lo + win.d_hi) / 2;
        let mut vc = u32::MAX;
        for &(d, _) in starts {
            let v = self.get((d, 0), &at((d, 0)), stamp);
            if v < vc {
                (c, vc) = (d, v);
            }
        }
        if vc == u32::MAX {
            vc = self.get((c, 0), &at((c, 0)), stamp);
        }
        (c, vc)
    }

    /// Whether the 1-D search from `starts` keeps `d` as its centre after the first LDSP step:
    /// its result is then within ±1 of `d` whatever the SDSP finds. `Err` gives the centre to
    /// [`Searcher::resume`] from otherwise (the LDSP points already costed are in the table).
    pub(super) fn converges_on<'a, const SQ: bool>(
        &mut self,
        win: Window,
        starts: &[(i32, i32)],
        stamp: u32,
        d: i32,
        at: impl Fn((i32, i32)) -> PixelCost<'a, SQ>,
    ) -> Result<(), (i32, u32)> {
        self.visited.clear();
        let (c, vc) = self.best_start(win, starts, stamp, &at);
        if c != d {
            return Err((c, vc));
        }
        for p in [(d + 2, 0), (d - 2, 0)] {
            if win.contains(p) && self.get(p, &at(p), stamp) < vc {
                return Err((c, vc));
            }
        }
        Ok(())
    }

    /// The 1-D search from the centre `(c, vc)` on: LDSP steps, SDSP, sides, second best.
    pub(super) fn resume<'a, const SQ: bool>(
        &mut self,
        win: Window,
        (mut c, mut vc): (i32, u32),
        stamp: u32,
        at: impl Fn((i32, i32)) -> PixelCost<'a, SQ>,
    ) -> Minimum {
        let (lo, hi) = (win.d_lo, win.d_hi);
        let get = |s: &mut Self, d: i32| s.get((d, 0), &at((d, 0)), stamp);
        for _ in 0..(hi - lo + 8) {
            let mut best = (c, vc);
            if c + 2 < hi {
                let v = get(self, c + 2);
                if v < best.1 {
                    best = (c + 2, v);
                }
            }
            if c - 2 >= lo {
                let v = get(self, c - 2);
                if v < best.1 {
                    best = (c - 2, v);
                }
            }
            if best.0 == c {
                break;
            }
            (c, vc) = best;
        }
        let vp = (c + 1 < hi).then(|| get(self, c + 1));
        let vm = (c > lo).then(|| get(self, c - 1));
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
            1 => (Some(vc), (d + 1 < hi).then(|| get(self, d + 1))),
            _ => ((d > lo).then(|| get(self, d - 1)), Some(vc)),
        };
        Minimum {
            d,
            dy: 0,
            cost,
            second: self.second(d),
            cm,
            cp,
        }
    }
}
