//! Diamond search of Zhu and Ma (2000) for block matching (thesis §4.3.3, Figure 18).
//!
//! What is implemented, precisely. The search runs over the 2D candidate grid (d, dy) — right
//! pixel (x − d, y + dy) — restricted to the epipolar band `d ∈ [min_disp, max_disp)`,
//! `|dy| ≤ max_dy` with `max_dy ∈ {0, 1}` (1 tolerates one row of residual misrectification):
//! 1. Start: the cheapest of the *predictors* — the integer match of the nearest matched pixel to
//!    the left on the same row and those of the pixels above (x, y − 1), (x + 1, y − 1) when
//!    matched (a pixel is "matched" when it passed the uniqueness and range checks). With no
//!    predictor (no matched pixel yet on the row and none above) every disparity of the range at
//!    dy = 0 is a start candidate (a one-pixel exhaustive seed). When the search from the
//!    predictors is rejected (typically the first pixels of a new surface, where the predictors
//!    carry the neighbouring surface's disparity) it is repeated once from a coarse seed, every
//!    4th disparity plus the first result. Zhu and Ma start at the zero motion vector of video
//!    coding; for stereo a spatial predictor plays that role, the window centre being
//!    meaningless for a disparity. These start rules are the only deviation from the paper.
//! 2. Large diamond search pattern (LDSP, 9 points: the centre, (±2, 0), (0, ±2), (±1, ±1)):
//!    evaluated around the centre; if the cheapest point is not the centre the pattern is
//!    recentred on it and repeated (already evaluated points are cached, so each step costs only
//!    the 3 or 5 new points of the paper).
//! 3. When the centre is the minimum, the small diamond pattern (SDSP, 5 points: centre,
//!    (±1, 0), (0, ±1)) is evaluated once and its minimum is the match.
//!
//! Points outside the band are skipped, so with `max_dy = 0` the LDSP degenerates to
//! {d − 2, d, d + 2} and the SDSP to {d − 1, d, d + 1}; with `max_dy = 1` an LDSP centred on
//! dy = 0 keeps 7 points (the (0, ±2) vertices fall outside the band), one centred on dy = ±1
//! keeps 5, and the SDSP keeps 5 or 4.
//!
//! Checks. The uniqueness test only sees the visited candidates at least 2 disparities away
//! (typically the LDSP points at d ± 2) — weaker than the exhaustive test, so the left–right
//! check carries more of the rejection. That check runs a right-reference diamond search (the same
//! search with the roles of the images swapped) giving `d_RL`, and a left match d survives only
//! if `|d − d_RL(x − d, y + dy)| ≤ 1`. With `max_dy = 0` it is run on demand for the right pixels
//! that left matches land on, started from the cheapest of the left match d and the right
//! matches above and to the left, and it stops as soon as its first LDSP step keeps d as the
//! centre: the SDSP can then only end at d − 1, d or d + 1, so the check passes whatever it
//! finds (the same outcome as the full search; tested). With `max_dy = 1` a full right pass
//! with its own predictors runs first over every right pixel.
//!
//! Cost of one candidate. Every cost is exact (integer sums) and kept in a table indexed by
//! (column, candidate) and stamped with its row; the table holds the current row and, where not
//! yet overwritten, the previous one. A candidate is thus costed
//! - for free when already in the table for this row (the LDSP/SDSP overlap, or — see below —
//!   a cost the other reference's search already needed);
//! - with two block rows (one in, one out: [`block_cost_down`](super::cost)) when the pixel
//!   above had the same candidate costed — the common case, since the pixel above is searched
//!   with nearly the same disparity and so nearly the same diamond points;
//! - with two block columns when the previous pixel of the row had it costed and the block is
//!   wider than a 16-byte SSE2 row (otherwise a full block is cheaper);
//! - else with a full S×S block (one SSE2 `psadbw`, or `pmaddwd` for MSE, per row up to 16 wide).
//!
//! With `max_dy = 0` the right pixel xr's cost at disparity d *is* the left pixel xr + d's cost
//! at d, so both searches share one table indexed by the left column and run row by row (left
//! searches of the row, then the right searches of the LR check): on a smooth surface the right
//! diamond's points (xr + d ± k, d ± k) are costs the left searches of the neighbours already
//! needed, so the LR check costs almost no new evaluation. With `max_dy = 1` the right cost at dy lies on another left row, so the right
//! pass runs first over the whole image with its own table.
//!
//! Known limitation (inherent to any local search): on *repetitive* texture whose repeated minima
//! lie outside the visited path, neither the uniqueness nor the LR check can see the ambiguity,
//! and the diamond accepts one of the equal minima (the one its predictor leads to), where the
//! exhaustive search rejects the pixel. Use [`Search::Exhaustive`](super::Search::Exhaustive)
//! when such texture is expected.

use super::block_match::{accepted, refine, BlockMatchConfig, Disparity, Geometry, Texture};
use super::candidate::PixelCost;
use crate::image::GrayImage;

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

/// An exact candidate cost and the stamp (row + 1) of the row it belongs to; 0 = never.
#[derive(Clone, Copy, Default)]
struct Entry {
    stamp: u32,
    value: u32,
}

/// The candidate window: d ∈ [d_lo, d_hi), |dy| ≤ dy_max.
#[derive(Clone, Copy)]
struct Window {
    d_lo: i32,
    d_hi: i32,
    dy_max: i32,
}

impl Window {
    #[inline]
    fn contains(&self, (d, dy): (i32, i32)) -> bool {
        d >= self.d_lo && d < self.d_hi && dy.abs() <= self.dy_max
    }
}

/// The result of one search: the integer match, its cost, the best visited cost at least 2
/// disparities away and the exact costs at d ∓ 1 (when inside the window).
#[derive(Clone, Copy)]
struct Found {
    d: i32,
    dy: i32,
    cost: u32,
    second: u32,
    cm: Option<u32>,
    cp: Option<u32>,
}

/// Diamond searches with the table of exact costs `[candidate][column]` (candidate-major: the
/// searches of neighbouring pixels, and the right searches reading left columns x ± k, touch
/// the same few table rows).
struct Searcher {
    table: Vec<Entry>,
    width: usize,
    /// Candidates visited by the current search with their costs (repeats allowed).
    visited: Vec<((i32, i32), u32)>,
    dmin: i32,
    max_dy: i32,
    evaluations: u64,
    shifted: u64,
}

impl Searcher {
    fn new(width: usize, nd: usize, dmin: i32, max_dy: i32) -> Self {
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
    fn reset(&mut self) {
        self.table.fill(Entry::default());
    }

    #[inline]
    fn candidate(&self, (d, dy): (i32, i32)) -> usize {
        ((d - self.dmin) * (2 * self.max_dy + 1) + dy + self.max_dy) as usize
    }

    /// Exact cost of candidate `p`, whose blocks `pc` describes (table column `pc.x`), for the
    /// row stamped `stamp`; records `p` as visited by the current search.
    #[inline(always)]
    fn get<const SQ: bool>(&mut self, p: (i32, i32), pc: &PixelCost<SQ>, stamp: u32) -> u32 {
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

    /// One diamond search in `win` from the cheapest of `starts`; `at(p)` gives the blocks of
    /// candidate p, `stamp` is the row's stamp.
    fn run<'a, const SQ: bool>(
        &mut self,
        win: Window,
        starts: &[(i32, i32)],
        stamp: u32,
        at: impl Fn((i32, i32)) -> PixelCost<'a, SQ>,
    ) -> Found {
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
        Found {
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
    ) -> Found {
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
    fn converges_on<'a, const SQ: bool>(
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
    fn resume<'a, const SQ: bool>(
        &mut self,
        win: Window,
        (mut c, mut vc): (i32, u32),
        stamp: u32,
        at: impl Fn((i32, i32)) -> PixelCost<'a, SQ>,
    ) -> Found {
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
        Found {
            d,
            dy: 0,
            cost,
            second: self.second(d),
            cm,
            cp,
        }
    }

    /// The cheapest visited cost at least 2 disparities from `d` (`u32::MAX` if none).
    #[inline]
    fn second(&self, d: i32) -> u32 {
        self.visited
            .iter()
            .filter(|(p, _)| (p.0 - d).abs() >= 2)
            .map(|&(_, v)| v)
            .min()
            .unwrap_or(u32::MAX)
    }
}

/// Step of the coarse seed used when a search from the predictors is rejected.
const RESEED: usize = 4;

/// "No predictor" marker in [`Predictors`].
const NONE: (i32, i32) = (i32::MIN, 0);

/// Predictors of one raster pass: the integer matches of the previous and current rows
/// ([`NONE`] where unmatched).
struct Predictors {
    prev: Vec<(i32, i32)>,
    cur: Vec<(i32, i32)>,
    starts: Vec<(i32, i32)>,
}

impl Predictors {
    fn new(width: usize) -> Self {
        Predictors {
            prev: vec![NONE; width + 1],
            cur: vec![NONE; width + 1],
            starts: Vec::with_capacity(64),
        }
    }
}

/// Diamond searches of the reference pixels x ∈ [x_lo, x_hi) of row y (textured ones only).
/// `window(x)` is the candidate window of column x, `at(x, p)` the blocks of candidate p of
/// pixel x; `accept(x, &found)` consumes a result and tells whether it is a predictor for the
/// neighbours.
#[allow(clippy::too_many_arguments)]
fn search_row<'a, const SQ: bool>(
    s: &mut Searcher,
    pr: &mut Predictors,
    y: usize,
    (x_lo, x_hi): (usize, usize),
    tex: &Texture,
    r: usize,
    window: impl Fn(usize) -> Window,
    at: impl Fn(usize, (i32, i32)) -> PixelCost<'a, SQ>,
    mut accept: impl FnMut(usize, &Found) -> bool,
) {
    std::mem::swap(&mut pr.prev, &mut pr.cur);
    pr.cur.fill(NONE);
    let stamp = y as u32 + 1;
    let mut last = NONE;
    for x in x_lo..x_hi {
        if !tex.ok(x, y, r) {
            continue;
        }
        let win = window(x);
        if win.d_lo >= win.d_hi {
            continue;
        }
        pr.starts.clear();
        for p in [last, pr.prev[x], pr.prev[x + 1]] {
            if p != NONE && win.contains(p) && !pr.starts.contains(&p) {
                pr.starts.push(p);
            }
        }
        if pr.starts.is_empty() {
            // No predictor: one-pixel exhaustive seed along dy = 0.
            pr.starts.extend((win.d_lo..win.d_hi).map(|d| (d, 0)));
        }
        let seeded = pr.starts.len() as i32 == win.d_hi - win.d_lo;
        let mut f = s.run(win, &pr.starts, stamp, |p| at(x, p));
        let mut ok = accept(x, &f);
        if !ok && !seeded {
            // Rejected from the predictors (e.g. a new surface): search again from a coarse
            // seed, every RESEED-th disparity (a basin is found when a start lies within the
            // LDSP's ±2 of it), keeping the first result as a start.
            pr.starts.clear();
            pr.starts.push((f.d, f.dy));
            pr.starts
                .extend((win.d_lo..win.d_hi).step_by(RESEED).map(|d| (d, 0)));
            f = s.run(win, &pr.starts, stamp, |p| at(x, p));
            ok = accept(x, &f);
        }
        if ok {
            last = (f.d, f.dy);
            pr.cur[x] = last;
        }
    }
}

/// Diamond-search block matching (see the module docs); fills `out`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn match_diamond<const SQ: bool>(
    left: &GrayImage,
    right: &GrayImage,
    cfg: &BlockMatchConfig,
    g: &Geometry,
    tex: &Texture,
    max_dy: i32,
    out: &mut Disparity,
) {
    let nd = (g.dmax - g.dmin) as usize;
    let (r, w) = (g.r, g.w);
    let (ld, rd) = (left.data(), right.data());
    let mut s = Searcher::new(w, nd, g.dmin, max_dy);
    // Left reference: left block (x, y) against right block (x − d, y + dy).
    let left_at = |y: usize| {
        move |x: usize, _: (i32, i32)| PixelCost::<SQ> {
            ld,
            rd,
            w,
            r,
            x,
            y,
            right_ref: false,
        }
    };
    let band = Window {
        d_lo: g.dmin,
        d_hi: g.dmax,
        dy_max: max_dy,
    };
    // Right reference: every right pixel a left match can land on; window keeps the left block
    // (xr + d, yr − dy) inside the image.
    let right_span = (
        (g.x_lo as i64 - g.dmax as i64 + 1).max(r as i64) as usize,
        (g.x_hi as i64 - g.dmin as i64).min((w - r) as i64) as usize,
    );
    let right_window = |xr: usize| Window {
        d_lo: g.dmin.max(r as i32 - xr as i32),
        d_hi: g.dmax.min((w - r) as i32 - xr as i32),
        dy_max: max_dy,
    };
    let tex_r = cfg
        .lr_check
        .then(|| Texture::new(right, cfg.block, cfg.min_texture));
    let write = |out: &mut Disparity, x: usize, y: usize, f: &Found, value: f32| {
        let i = y * w + x;
        out.values[i] = value;
        out.valid[i] = true;
        out.cost[i] = cfg.cost.normalize(f.cost, cfg.block);
        out.dy[i] = f.dy as i8;
    };
    let mut lp = Predictors::new(w);
    let mut rp = Predictors::new(w);
    match &tex_r {
        Some(tex_r) if max_dy == 0 => {
            // Shared table, row by row: left searches, right searches, LR check.
            let mut left_row: Vec<(usize, Found, f32)> = Vec::with_capacity(w);
            let mut exact = vec![false; w];
            for y in g.y_lo..g.y_hi {
                left_row.clear();
                let accept = |x: usize, f: &Found| {
                    let Some(v) = refine(cfg, f.d, f.cost, f.second, f.cm, f.cp) else {
                        return false;
                    };
                    left_row.push((x, *f, v));
                    true
                };
                search_row(
                    &mut s,
                    &mut lp,
                    y,
                    (g.x_lo, g.x_hi),
                    tex,
                    r,
                    |_| band,
                    left_at(y),
                    accept,
                );
                // Right pixel xr at disparity d = left pixel xr + d at d: same table column.
                let shared_at = |xr: usize, (d, _): (i32, i32)| PixelCost::<SQ> {
                    ld,
                    rd,
                    w,
                    r,
                    x: (xr as i64 + d as i64) as usize,
                    y,
                    right_ref: false,
                };
                std::mem::swap(&mut rp.prev, &mut rp.cur);
                rp.cur.fill(NONE);
                let stamp = y as u32 + 1;
                // `exact[xr]`: whether `rp.cur[xr]` is the right search's result, or only the
                // centre its LDSP converged on (the result is then within ±1 of it).
                exact.fill(false);
                let mut last_r = NONE;
                for &(x, ref f, v) in &left_row {
                    let xr = (x as i64 - f.d as i64) as usize;
                    let known = rp.cur[xr].0;
                    let consistent = if known != NONE.0 && exact[xr] {
                        (known - f.d).abs() <= 1
                    } else if known != NONE.0 && known == f.d {
                        true
                    } else {
                        // Search xr from the left match and from the right matches above it.
                        if !tex_r.ok(xr, y, r) {
                            continue;
                        }
                        let win = right_window(xr);
                        rp.starts.clear();
                        for p in [(f.d, 0), rp.prev[xr], rp.prev[xr + 1], last_r] {
                            if p != NONE && win.contains(p) && !rp.starts.contains(&p) {
                                rp.starts.push(p);
                            }
                        }
                        match s.converges_on(win, &rp.starts, stamp, f.d, |p| shared_at(xr, p)) {
                            Ok(()) => {
                                rp.cur[xr] = (f.d, 0);
                                last_r = rp.cur[xr];
                                true
                            }
                            Err(start) => {
                                let d_rl = s.resume(win, start, stamp, |p| shared_at(xr, p)).d;
                                rp.cur[xr] = (d_rl, 0);
                                last_r = rp.cur[xr];
                                exact[xr] = true;
                                (d_rl - f.d).abs() <= 1
                            }
                        }
                    };
                    if consistent {
                        write(out, x, y, f, v);
                    }
                }
            }
        }
        _ => {
            // Separate passes: right reference over the whole image first (own table), then the
            // left reference checking each match against it.
            let mut right_raw: Vec<Option<i32>> = Vec::new();
            if let Some(tex_r) = &tex_r {
                right_raw = vec![None; w * left.height()];
                for yr in g.y_lo..g.y_hi {
                    let right_at = |xr: usize, _: (i32, i32)| PixelCost::<SQ> {
                        ld,
                        rd,
                        w,
                        r,
                        x: xr,
                        y: yr,
                        right_ref: true,
                    };
                    let accept = |xr: usize, f: &Found| {
                        right_raw[yr * w + xr] = Some(f.d);
                        accepted(cfg, f.d, f.cost, f.second, f.cm, f.cp)
                    };
                    search_row(
                        &mut s,
                        &mut rp,
                        yr,
                        right_span,
                        tex_r,
                        r,
                        right_window,
                        right_at,
                        accept,
                    );
                }
                s.reset();
            }
            for y in g.y_lo..g.y_hi {
                let accept = |x: usize, f: &Found| {
                    let Some(v) = refine(cfg, f.d, f.cost, f.second, f.cm, f.cp) else {
                        return false;
                    };
                    if cfg.lr_check {
                        let xr = (x as i64 - f.d as i64) as usize;
                        let yr = (y as i64 + f.dy as i64) as usize;
                        if !matches!(right_raw[yr * w + xr], Some(d_rl) if (d_rl - f.d).abs() <= 1)
                        {
                            return false;
                        }
                    }
                    write(out, x, y, f, v);
                    true
                };
                search_row(
                    &mut s,
                    &mut lp,
                    y,
                    (g.x_lo, g.x_hi),
                    tex,
                    r,
                    |_| band,
                    left_at(y),
                    accept,
                );
            }
        }
    }
    out.evaluations = s.evaluations;
    out.shifted = s.shifted;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stereo::{match_blocks, Cost, Search};
    use rand::{RngExt, SeedableRng};

    const W: usize = 256;
    const H: usize = 160;
    /// Board (in front) and background disparities, pixels.
    const D_BOARD: i32 = 23;
    const D_BACK: i32 = 9;
    /// Board columns and rows in the left image.
    const BOARD: (usize, usize, usize, usize) = (110, 200, 40, 120);

    /// Random texture smoothed by a 3×3 box (a realistic, fully textured surface).
    fn texture(w: usize, h: usize, seed: u64) -> Vec<u8> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let raw: Vec<u32> = (0..w * h).map(|_| rng.random_range(0..256u32)).collect();
        let mut out = vec![0u8; w * h];
        for y in 0..h {
            for x in 0..w {
                let (mut s, mut n) = (0, 0);
                for yy in y.saturating_sub(1)..(y + 2).min(h) {
                    for xx in x.saturating_sub(1)..(x + 2).min(w) {
                        s += raw[yy * w + xx];
                        n += 1;
                    }
                }
                out[y * w + x] = (s / n) as u8;
            }
        }
        out
    }

    fn on_board(x: usize, y: usize) -> bool {
        (BOARD.0..BOARD.1).contains(&x) && (BOARD.2..BOARD.3).contains(&y)
    }

    /// An exact rectified pair: a board at disparity `D_BOARD` in front of a background at
    /// `D_BACK`, both shifted by whole pixels (right pixel x − d shows left pixel x), so the
    /// true disparity of every visible left pixel is known exactly. Also returns the truth.
    fn pair() -> (GrayImage, GrayImage, Vec<i32>) {
        let pad = 64;
        let back = texture(W + pad, H, 1);
        let board = texture(W + pad, H, 2);
        let left = GrayImage::from_fn(W, H, |x, y| {
            if on_board(x, y) {
                board[y * (W + pad) + x]
            } else {
                back[y * (W + pad) + x]
            }
        });
        let right = GrayImage::from_fn(W, H, |xr, y| {
            let xb = xr + D_BOARD as usize;
            if on_board(xb, y) {
                board[y * (W + pad) + xb]
            } else {
                back[y * (W + pad) + xr + D_BACK as usize]
            }
        });
        let truth = (0..W * H)
            .map(|i| {
                if on_board(i % W, i / W) {
                    D_BOARD
                } else {
                    D_BACK
                }
            })
            .collect();
        (left, right, truth)
    }

    /// Pixels whose whole block sees one surface, not occluded in the right image, and whose
    /// disparity range fits the image: there the exact truth must be recovered.
    fn clean(x: usize, y: usize, r: usize, d_max: i32) -> bool {
        if x < r + d_max as usize || x + r >= W || y < r || y + r >= H {
            return false;
        }
        let board = on_board(x, y);
        let uniform = (y - r..=y + r).all(|yy| (x - r..=x + r).all(|xx| on_board(xx, yy) == board));
        // Background blocks whose right match lies (partly) behind the board are occluded.
        let occluded = !board
            && (y - r..=y + r).any(|yy| {
                (x - r..=x + r).any(|xx| on_board(xx - D_BACK as usize + D_BOARD as usize, yy))
            });
        uniform && !occluded
    }

    fn cfg(cost: Cost, search: Search, subpixel: bool) -> BlockMatchConfig {
        BlockMatchConfig {
            block: 9,
            min_disp: 0,
            max_disp: 32,
            cost,
            search,
            subpixel,
            ..BlockMatchConfig::default()
        }
    }

    /// Exact integer shifts: both searches recover the true integer disparity on ≥ 99 % of the
    /// clean pixels (SAD, MAD, MSE); with sub-pixel refinement the error is stated and bounded.
    #[test]
    fn exact_pair_gives_true_disparity() {
        let (l, r, truth) = pair();
        for cost in [Cost::Sad, Cost::Mad, Cost::Mse] {
            for search in [Search::Exhaustive, Search::Diamond { max_dy: 0 }] {
                let c = cfg(cost, search, false);
                let d = match_blocks(&l, &r, &c).unwrap();
                let (mut n, mut hit, mut wrong) = (0usize, 0usize, 0usize);
                for y in 0..H {
                    for x in 0..W {
                        if clean(x, y, 4, 32) {
                            n += 1;
                            match d.get(x, y) {
                                Some(v) if v == truth[y * W + x] as f32 => hit += 1,
                                Some(_) => wrong += 1,
                                None => {}
                            }
                        }
                    }
                }
                println!(
                    "{cost:?} {search:?}: {hit} right, {wrong} wrong, {} invalid of {n}",
                    n - hit - wrong
                );
                let rate = hit as f64 / n as f64;
                assert!(n > 20_000, "{n} clean pixels");
                assert!(rate >= 0.99, "{cost:?} {search:?}: {rate} of {n}");
                // Sub-pixel: the parabola vertex of an exact integer shift lies near it.
                let d = match_blocks(&l, &r, &cfg(cost, search, true)).unwrap();
                let mut err: Vec<f32> = (0..W * H)
                    .filter(|&i| clean(i % W, i / W, 4, 32) && d.valid[i])
                    .map(|i| (d.values[i] - truth[i] as f32).abs())
                    .collect();
                err.sort_by(f32::total_cmp);
                let (med, p95) = (err[err.len() / 2], err[err.len() * 95 / 100]);
                println!(
                    "{cost:?} {search:?}: integer = truth on {:.2} % of {n}; sub-pixel |err| median {med:.3}, p95 {p95:.3} px",
                    100.0 * rate
                );
                assert!(
                    med <= 0.15 && p95 <= 0.35,
                    "{cost:?} {search:?}: {med} {p95}"
                );
            }
        }
    }

    /// The diamond returns the exhaustive integer disparity on ≥ 98 % of the pixels valid in
    /// both, keeps ≥ 95 % of the exhaustive valid pixels and costs far fewer candidates.
    #[test]
    fn diamond_agrees_with_exhaustive_on_an_occluding_board() {
        let (l, r, _) = pair();
        for cost in [Cost::Sad, Cost::Mad, Cost::Mse] {
            let ex = match_blocks(&l, &r, &cfg(cost, Search::Exhaustive, true)).unwrap();
            let di = match_blocks(&l, &r, &cfg(cost, Search::Diamond { max_dy: 0 }, true)).unwrap();
            let (mut both, mut same) = (0usize, 0usize);
            for i in 0..W * H {
                if ex.valid[i] && di.valid[i] {
                    both += 1;
                    same += (ex.values[i].round() == di.values[i].round()) as usize;
                }
            }
            let rate = same as f64 / both as f64;
            println!(
                "{cost:?}: agreement {:.2} % of {both}; valid {} vs {}; candidates {} vs {}",
                100.0 * rate,
                di.valid_count(),
                ex.valid_count(),
                di.evaluations,
                ex.evaluations
            );
            assert!(rate >= 0.98, "{cost:?}: {rate}");
            assert!(di.valid_count() as f64 >= 0.95 * ex.valid_count() as f64);
            assert!(di.evaluations * 5 < ex.evaluations);
        }
    }

    /// The LR check's early exit: when the search from `starts` keeps `d` as the LDSP centre,
    /// the full search ends within ±1 of `d`; otherwise resuming gives the full search's result.
    #[test]
    fn early_exit_matches_the_full_search() {
        let (l, r, _) = pair();
        let (ld, rd) = (l.data(), r.data());
        let (nd, rad, y) = (32usize, 4usize, 60usize);
        let win = Window {
            d_lo: 0,
            d_hi: nd as i32,
            dy_max: 0,
        };
        let at = |x: usize| {
            move |_: (i32, i32)| PixelCost::<false> {
                ld,
                rd,
                w: W,
                r: rad,
                x,
                y,
                right_ref: false,
            }
        };
        let (mut exits, mut resumed) = (0, 0);
        for x in 40..W - rad {
            for d0 in [3, 9, 10, 17, 23, 25] {
                let mut a = Searcher::new(W, nd, 0, 0);
                let mut b = Searcher::new(W, nd, 0, 0);
                let full = b.run(win, &[(d0, 0)], y as u32 + 1, at(x));
                match a.converges_on(win, &[(d0, 0)], y as u32 + 1, d0, at(x)) {
                    Ok(()) => {
                        exits += 1;
                        assert!((full.d - d0).abs() <= 1, "x {x} d0 {d0}: {}", full.d);
                    }
                    Err(start) => {
                        resumed += 1;
                        assert_eq!(a.resume(win, start, y as u32 + 1, at(x)).d, full.d);
                    }
                }
            }
        }
        assert!(exits > 100 && resumed > 100, "{exits} {resumed}");
    }
}
