//! One raster row of diamond searches with spatial predictors (the start rule of [`super`]):
//! each textured reference pixel starts from the integer matches of the nearest matched pixel
//! to its left and of the pixels above, (x, y − 1) and (x + 1, y − 1); with none, from every
//! disparity at dy = 0; when rejected, once more from a coarse seed.

use super::super::candidate::PixelCost;
use super::super::checks::{Minimum, Texture};
use super::table::Searcher;
use super::Window;

/// Step of the coarse seed used when a search from the predictors is rejected.
const RESEED: usize = 4;

/// "No predictor" marker in [`Predictors`].
pub(super) const NONE: (i32, i32) = (i32::MIN, 0);

/// Predictors of one raster pass: the integer matches of the previous and current rows
/// ([`NONE`] where unmatched).
pub(super) struct Predictors {
    pub(super) prev: Vec<(i32, i32)>,
    pub(super) cur: Vec<(i32, i32)>,
    pub(super) starts: Vec<(i32, i32)>,
}

impl Predictors {
    /// No predictor yet, for images `width` wide.
    pub(super) fn new(width: usize) -> Self {
        Predictors {
            prev: vec![NONE; width + 1],
            cur: vec![NONE; width + 1],
            starts: Vec::with_capacity(64),
        }
    }

    /// Moves to the next row: the current row's matches become the row above.
    #[inline]
    pub(super) fn next_row(&mut self) {
        std::mem::swap(&mut self.prev, &mut self.cur);
        self.cur.fill(NONE);
    }
}

/// One reference image's raster pass: the reference pixels x ∈ [span.0, span.1) that are
/// textured (`tex`, block radius `r`), `window(x)` the candidate window of column x and
/// `at(x, y)` the blocks of pixel (x, y) (whatever the candidate).
pub(super) struct Pass<'t, Win, At> {
    pub(super) span: (usize, usize),
    pub(super) tex: &'t Texture,
    pub(super) r: usize,
    pub(super) window: Win,
    pub(super) at: At,
}

impl<'a, Win, At, const SQ: bool> Pass<'_, Win, At>
where
    Win: Fn(usize) -> Window,
    At: Fn(usize, usize) -> PixelCost<'a, SQ>,
{
    /// Diamond searches of the pass's pixels of row y; `accept(x, &found)` consumes a result
    /// and tells whether it is a predictor for the neighbours.
    pub(super) fn search_row(
        &self,
        s: &mut Searcher,
        pr: &mut Predictors,
        y: usize,
        mut accept: impl FnMut(usize, &Minimum) -> bool,
    ) {
        pr.next_row();
        let stamp = y as u32 + 1;
        let mut last = NONE;
        for x in self.span.0..self.span.1 {
            if !self.tex.ok(x, y, self.r) {
                continue;
            }
            let win = (self.window)(x);
            if win.d_lo >= win.d_hi {
                continue;
            }
            // The distinct predictors in the window (on the stack: the common case).
            let (mut buf, mut n) = ([NONE; 3], 0);
            for p in [last, pr.prev[x], pr.prev[x + 1]] {
                if p != NONE && win.contains(p) && !buf[..n].contains(&p) {
                    buf[n] = p;
                    n += 1;
                }
            }
            let starts: &[(i32, i32)] = if n == 0 {
                // No predictor: one-pixel exhaustive seed along dy = 0.
                pr.starts.clear();
                pr.starts.extend((win.d_lo..win.d_hi).map(|d| (d, 0)));
                &pr.starts
            } else {
                &buf[..n]
            };
            let seeded = starts.len() as i32 == win.d_hi - win.d_lo;
            let mut f = s.run(win, starts, stamp, move |_| (self.at)(x, y));
            let mut ok = accept(x, &f);
            if !ok && !seeded {
                // Rejected from the predictors (e.g. a new surface): search again from a coarse
                // seed, every RESEED-th disparity (a basin is found when a start lies within the
                // LDSP's ±2 of it), keeping the first result as a start.
                pr.starts.clear();
                pr.starts.push((f.d, f.dy));
                pr.starts
                    .extend((win.d_lo..win.d_hi).step_by(RESEED).map(|d| (d, 0)));
                f = s.run(win, &pr.starts, stamp, move |_| (self.at)(x, y));
                ok = accept(x, &f);
            }
            if ok {
                last = (f.d, f.dy);
                pr.cur[x] = last;
            }
        }
    }
}
