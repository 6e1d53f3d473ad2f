//! The diamond search's table of exact candidate costs (see [`super`] for the cost rules).
//!
//! A candidate (d, dy) of the reference pixel at table column x — right pixel (x − d, y + dy)
//! for the left reference — has one exact raw cost (Eq 4.117–4.119, integer sums), kept in a
//! table `[candidate][column]` stamped with its row (stamp = y + 1, 0 = never). A cost is
//! looked up when stamped with the current row, else derived exactly from the same candidate
//! at the pixel above (stamp of the previous row: two block rows) or at the previous pixel of
//! the row (two block columns, when that pays), else computed over the full S×S block.

use super::super::candidate::PixelCost;
use super::probe::Probe;

/// An exact candidate cost and the stamp (row + 1) of the row it belongs to; 0 = never.
#[derive(Clone, Copy, Default)]
struct Entry {
    stamp: u32,
    value: u32,
}

/// Diamond searches with the table of exact costs `[candidate][column]` (candidate-major: the
/// searches of neighbouring pixels, and the right searches reading left columns x ± k, touch
/// the same few table rows).
pub(super) struct Searcher {
    table: Vec<Entry>,
    width: usize,
    /// Candidates visited by the current search with their costs (repeats allowed).
    pub(super) visited: Vec<((i32, i32), u32)>,
    dmin: i32,
    max_dy: i32,
    /// Distinct costs computed.
    pub(super) evaluations: u64,
    /// Of those, the costs derived incrementally (two block rows or columns).
    pub(super) shifted: u64,
}

impl Searcher {
    /// An empty table for `width` columns, `nd` disparities from `dmin` and |dy| ≤ `max_dy`.
    pub(super) fn new(width: usize, nd: usize, dmin: i32, max_dy: i32) -> Self {
        let nk = nd * (2 * max_dy as usize + 1);
        Searcher {
            table: vec![Entry::default(); width * nk],
            width,
            visited: Vec::with_capacity(4 * nk),
            dmin,
            max_dy,
            evaluations: 0,
            shifted: 0,
        }
    }

    /// Forgets every cost (between passes with different table layouts).
    pub(super) fn reset(&mut self) {
        self.table.fill(Entry::default());
    }

    /// Table row of candidate (d, dy).
    #[inline]
    fn candidate(&self, (d, dy): (i32, i32)) -> usize {
        ((d - self.dmin) * (2 * self.max_dy + 1) + dy + self.max_dy) as usize
    }

    /// Exact cost of candidate `p`, whose blocks `pc` describes (table column `pc.x`), for the
    /// row stamped `stamp`; records `p` as visited by the current search.
    #[inline(always)]
    pub(super) fn get<const SQ: bool>(
        &mut self,
        p: (i32, i32),
        pc: &PixelCost<SQ>,
        stamp: u32,
    ) -> u32 {
        let v = self.cost(p, pc, stamp);
        self.visited.push((p, v));
        v
    }

    /// Exact cost of candidate `p` (see [`Searcher::get`]), from the table when there.
    #[inline(always)]
    fn cost<const SQ: bool>(&mut self, p: (i32, i32), pc: &PixelCost<SQ>, stamp: u32) -> u32 {
        let i = self.candidate(p) * self.width + pc.x;
        let e = self.table[i];
        if e.stamp == stamp {
            return e.value;
        }
        self.evaluations += 1;
        let value = if e.stamp + 1 == stamp {
            // Same candidate costed at the pixel above: one block row in, one out.
            self.shifted += 1;
            pc.down(e.value, p.0, p.1)
        } else if pc.shift_pays() && pc.x > 0 && self.table[i - 1].stamp == stamp {
            // Same candidate costed at the previous pixel of the row: one column in, one out.
            self.shifted += 1;
            pc.shift(self.table[i - 1].value, p.0, p.1)
        } else {
            pc.block(p.0, p.1)
        };
        self.table[i] = Entry { stamp, value };
        value
    }

    /// Exact cost of candidate (d, 0) of the one-row search of `probe` (the rules of
    /// [`Searcher::cost`], table column `probe.column(d)`); records it as visited when `T`.
    #[inline(always)]
    pub(super) fn get_line<const SQ: bool, const R: bool, const T: bool>(
        &mut self,
        probe: &Probe<SQ, R>,
        d: i32,
        stamp: u32,
    ) -> u32 {
        debug_assert_eq!(self.max_dy, 0);
        let col = probe.column(d);
        let i = (d - self.dmin) as usize * self.width + col;
        let e = self.table[i];
        let value = if e.stamp == stamp {
            e.value
        } else {
            self.evaluations += 1;
            let value = if e.stamp + 1 == stamp {
                self.shifted += 1;
                probe.down(e.value, d)
            } else if probe.shift_pays() && col > 0 && self.table[i - 1].stamp == stamp {
                self.shifted += 1;
                probe.shift(self.table[i - 1].value, d)
            } else {
                probe.block(d)
            };
            self.table[i] = Entry { stamp, value };
            value
        };
        if T {
            self.visited.push(((d, 0), value));
        }
        value
    }

    /// The cheapest visited cost at least 2 disparities from `d` (`u32::MAX` if none).
    #[inline]
    pub(super) fn second(&self, d: i32) -> u32 {
        self.visited
            .iter()
            .filter(|(p, _)| (p.0 - d).abs() >= 2)
            .map(|&(_, v)| v)
            .min()
            .unwrap_or(u32::MAX)
    }
}
