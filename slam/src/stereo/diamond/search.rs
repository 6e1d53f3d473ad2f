//! The diamond search proper (Zhu and Ma 2000; thesis §4.3.3, Figure 18): from the cheapest
//! start, large diamond (LDSP) steps until the centre is the cheapest point, then one small
//! diamond (SDSP) step, over the candidates (d, dy) of a [`Window`] — right pixel (x − d, y + dy).
//! A one-row window (dy = 0) has its own 1-D path visiting the same points in the same order.

use super::super::candidate::PixelCost;
use super::super::checks::Minimum;
use super::probe::Probe;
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
    #[inline(always)]
    pub(super) fn run<'a, const SQ: bool>(
        &mut self,
        win: Window,
        starts: &[(i32, i32)],
        stamp: u32,
        at: impl Fn((i32, i32)) -> PixelCost<'a, SQ>,
    ) -> Minimum {
        self.visited.clear();
        if win.dy_max == 0 {
            let probe = Probe::<SQ, false>::new(&at((0, 0)));
            return self.run_line(win, starts, stamp, &probe);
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
}
