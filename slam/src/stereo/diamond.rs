//! Diamond search of Zhu and Ma (2000) for block matching (thesis §4.3.3, Figure 18).
//!
//! What is implemented, precisely. The search runs over the 2D candidate grid (d, dy) — right
//! pixel (x − d, y + dy) — restricted to the epipolar band `d ∈ [min_disp, max_disp)`,
//! `|dy| ≤ max_dy` with `max_dy ∈ {0, 1}` (1 tolerates one row of residual misrectification):
//! 1. Start: the cheapest of the *predictors* — the integer match of the nearest valid pixel to
//!    the left on the same row and those of the pixels above (x, y − 1), (x + 1, y − 1) when
//!    valid. With no valid predictor (no valid pixel yet on the row and none above) every
//!    disparity of the range at dy = 0 is a start candidate (a one-pixel exhaustive seed).
//!    Zhu and Ma start at the zero motion vector of video coding; for stereo a spatial predictor
//!    plays that role, the window centre being meaningless for a disparity. This is the only
//!    deviation from the paper.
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
//! Block costs are evaluated with partial distortion elimination: the row-by-row sum stops as soon
//! as it exceeds the uniqueness bound of the current best, giving a lower bound that is enough to
//! discard the candidate and to prove the uniqueness test; the costs needed by the sub-pixel
//! parabola (d ± 1 of the final match) are always exact. A candidate already costed exactly at the
//! previous pixel of the row is updated incrementally (one block column in, one out) when that is
//! cheaper than a full block (MSE, or blocks wider than 16; SAD up to 16 wide uses one SSE2
//! `psadbw` per row instead). The uniqueness test only sees the visited
//! candidates at least 2 disparities away (typically the LDSP points at d ± 2) — weaker than the
//! exhaustive test, so the left–right check carries more of the rejection. That check is a
//! genuine two-map check: a separate right-reference pass (the same diamond search, its own
//! predictors taken from the right image's neighbours) gives `d_RL` for every right pixel, and a
//! left match d survives only if `|d − d_RL(x − d, y + dy)| ≤ 1`.
//!
//! Known limitation (inherent to any local search): on *repetitive* texture whose repeated minima
//! lie outside the visited path, neither the uniqueness nor the LR check can see the ambiguity,
//! and the diamond accepts one of the equal minima (the one its predictor leads to), where the
//! exhaustive search rejects the pixel. Use [`Search::Exhaustive`](super::Search::Exhaustive)
//! when such texture is expected.

use super::block_match::{
    refine, uniqueness_bound, BlockMatchConfig, Disparity, Geometry, Texture,
};
use super::candidate::PixelCost;
use crate::image::GrayImage;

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
const SDSP: [(i32, i32); 4] = [(1, 0), (-1, 0), (0, 1), (0, -1)];

#[derive(Clone, Copy, Default)]
struct Entry {
    stamp: u32,
    value: u32,
    exact: bool,
}

/// The candidate window: d ∈ [d_lo, d_hi), |dy| ≤ dy_max.
#[derive(Clone, Copy)]
struct Window {
    d_lo: i32,
    d_hi: i32,
    dy_max: i32,
}

impl Window {
    fn contains(&self, (d, dy): (i32, i32)) -> bool {
        d >= self.d_lo && d < self.d_hi && dy.abs() <= self.dy_max
    }
}

struct Found {
    d: i32,
    dy: i32,
    cost: u32,
    second: u32,
    cm: Option<u32>,
    cp: Option<u32>,
}

/// Per-search cache of evaluated candidates (generation-stamped, no clearing per pixel), plus
/// the previous pixel's cache for incremental (shifted) costs.
struct Searcher {
    memo: Vec<Entry>,
    memo_prev: Vec<Entry>,
    stamp: u32,
    adjacent: bool,
    visited: Vec<(i32, i32)>,
    dmin: i32,
    max_dy: i32,
    evaluations: u64,
    shifted: u64,
    cfg: BlockMatchConfig,
}

impl Searcher {
    fn new(nd: usize, dmin: i32, max_dy: i32, cfg: BlockMatchConfig) -> Self {
        let n = nd * (2 * max_dy as usize + 1);
        Searcher {
            memo: vec![Entry::default(); n],
            memo_prev: vec![Entry::default(); n],
            stamp: 1,
            adjacent: false,
            visited: Vec::with_capacity(64),
            dmin,
            max_dy,
            evaluations: 0,
            shifted: 0,
            cfg,
        }
    }

    fn index(&self, (d, dy): (i32, i32)) -> usize {
        ((d - self.dmin) * (2 * self.max_dy + 1) + dy + self.max_dy) as usize
    }

    /// Starts a search; `adjacent` when the previous search was the pixel just to the left.
    fn begin(&mut self, adjacent: bool) {
        if self.stamp >= u32::MAX - 2 {
            self.memo.fill(Entry::default());
            self.memo_prev.fill(Entry::default());
            self.stamp = 1;
        }
        std::mem::swap(&mut self.memo, &mut self.memo_prev);
        self.stamp += 1;
        self.adjacent = adjacent;
        self.visited.clear();
    }

    /// The limit above which a candidate is certainly worse than `best` and not ambiguous.
    fn limit(&self, best: u32) -> u32 {
        if best == u32::MAX {
            return u32::MAX;
        }
        // Truncation is floor for the non-negative bound (and avoids a libm call).
        (uniqueness_bound(&self.cfg, best) as u64 + 1).min(u32::MAX as u64) as u32
    }

    fn get<const SQ: bool>(&mut self, p: (i32, i32), limit: u32, pc: &PixelCost<SQ>) -> u32 {
        let i = self.index(p);
        let e = self.memo[i];
        if e.stamp == self.stamp && (e.exact || e.value >= limit) {
            return e.value;
        }
        if e.stamp != self.stamp {
            self.visited.push(p);
        }
        let prev = self.memo_prev[i];
        let (value, exact) =
            if self.adjacent && prev.exact && prev.stamp + 1 == self.stamp && pc.shift_pays() {
                self.shifted += 1;
                (pc.shift(prev.value, p.0, p.1), true)
            } else {
                let v = pc.block(p.0, p.1, limit);
                (v, v < limit)
            };
        self.evaluations += 1;
        self.memo[i] = Entry {
            stamp: self.stamp,
            value,
            exact,
        };
        value
    }

    fn search<const SQ: bool>(
        &mut self,
        win: Window,
        starts: &[(i32, i32)],
        adjacent: bool,
        pc: &PixelCost<SQ>,
    ) -> Found {
        self.begin(adjacent);
        let mut centre = ((win.d_lo + win.d_hi) / 2, 0);
        let mut cost = u32::MAX;
        for &s in starts.iter().filter(|s| win.contains(**s)) {
            let v = self.get(s, self.limit(cost), pc);
            if v < cost {
                centre = s;
                cost = v;
            }
        }
        if cost == u32::MAX {
            cost = self.get(centre, u32::MAX, pc);
        }
        // Large diamond until the centre is the minimum (bounded: the cost strictly decreases).
        for _ in 0..(win.d_hi - win.d_lo + 8) {
            let mut best = (centre, cost);
            for off in LDSP {
                let p = (centre.0 + off.0, centre.1 + off.1);
                if win.contains(p) {
                    let v = self.get(p, self.limit(best.1), pc);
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
        // Small diamond, exact costs.
        let mut best = (centre, cost);
        for off in SDSP {
            let p = (centre.0 + off.0, centre.1 + off.1);
            if win.contains(p) {
                let v = self.get(p, u32::MAX, pc);
                if v < best.1 {
                    best = (p, v);
                }
            }
        }
        let ((d, dy), cost) = best;
        let cm = win
            .contains((d - 1, dy))
            .then(|| self.get((d - 1, dy), u32::MAX, pc));
        let cp = win
            .contains((d + 1, dy))
            .then(|| self.get((d + 1, dy), u32::MAX, pc));
        let second = self
            .visited
            .iter()
            .filter(|p| (p.0 - d).abs() >= 2)
            .map(|&p| self.memo[self.index(p)].value)
            .min()
            .unwrap_or(u32::MAX);
        Found {
            d,
            dy,
            cost,
            second,
            cm,
            cp,
        }
    }
}

/// Rows and columns of reference pixels visited by one pass.
struct Span {
    x_lo: usize,
    x_hi: usize,
    y_lo: usize,
    y_hi: usize,
}

/// One raster pass of diamond searches over a reference image (`right_ref` selects which).
/// `window(x)` is the candidate window of column x, `tex` the texture test of the reference
/// image; `accept(x, y, &found)` consumes a result and tells whether it may serve as a predictor
/// for the neighbours.
#[allow(clippy::too_many_arguments)]
fn pass<const SQ: bool>(
    s: &mut Searcher,
    span: &Span,
    (left, right): (&GrayImage, &GrayImage),
    r: usize,
    right_ref: bool,
    tex: &Texture,
    window: impl Fn(usize) -> Window,
    mut accept: impl FnMut(usize, usize, &Found) -> bool,
) {
    let w = left.width();
    let mut raw_prev: Vec<Option<(i32, i32)>> = vec![None; w + 1];
    let mut raw_cur: Vec<Option<(i32, i32)>> = vec![None; w + 1];
    let mut starts: Vec<(i32, i32)> = Vec::with_capacity(64);
    for y in span.y_lo..span.y_hi {
        std::mem::swap(&mut raw_prev, &mut raw_cur);
        raw_cur.fill(None);
        let mut last: Option<usize> = None;
        let mut last_valid: Option<(i32, i32)> = None;
        for x in span.x_lo..span.x_hi {
            if !tex.ok(x, y, r) {
                continue;
            }
            let win = window(x);
            if win.d_lo >= win.d_hi {
                continue;
            }
            starts.clear();
            let preds = [last_valid, raw_prev[x], raw_prev[x + 1]];
            for p in preds.into_iter().flatten() {
                if win.contains(p) && !starts.contains(&p) {
                    starts.push(p);
                }
            }
            if starts.is_empty() {
                // No valid predictor: one-pixel exhaustive seed along dy = 0.
                starts.extend((win.d_lo..win.d_hi).map(|d| (d, 0)));
            }
            let pc = PixelCost::<SQ> {
                ld: left.data(),
                rd: right.data(),
                w,
                r,
                x,
                y,
                right_ref,
            };
            let adjacent = last == Some(x.wrapping_sub(1));
            let f = s.search(win, &starts, adjacent, &pc);
            last = Some(x);
            if accept(x, y, &f) {
                raw_cur[x] = Some((f.d, f.dy));
                last_valid = raw_cur[x];
            }
        }
    }
}

/// Diamond-search block matching (see the module docs); fills `out`.
///
/// Two independent passes: the right-reference pass (right pixel (xr, yr) against left blocks
/// at (xr + d, yr − dy)) gives the raw right→left disparities; the left-reference pass then
/// matches every left pixel and keeps it only if the right pass at its match agrees within 1.
/// Costs of a candidate already evaluated exactly at the previous pixel of the row are updated
/// incrementally (one block column in, one out) instead of being recomputed.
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
    let mut s = Searcher::new(nd, g.dmin, max_dy, *cfg);
    let (r, w) = (g.r, g.w);
    // Right-reference pass over every right pixel a left match can land on.
    let mut right_raw: Vec<Option<i32>> = vec![None; w * left.height()];
    if cfg.lr_check {
        let tex_r = Texture::new(right, cfg.block, cfg.min_texture);
        let span = Span {
            x_lo: (g.x_lo as i64 - g.dmax as i64 + 1).max(r as i64) as usize,
            x_hi: (g.x_hi as i64 - g.dmin as i64).min((w - r) as i64) as usize,
            y_lo: g.y_lo,
            y_hi: g.y_hi,
        };
        let window = |xr: usize| Window {
            d_lo: g.dmin.max(r as i32 - xr as i32),
            d_hi: g.dmax.min((w - r) as i32 - xr as i32),
            dy_max: max_dy,
        };
        let accept = |xr: usize, yr: usize, f: &Found| {
            right_raw[yr * w + xr] = Some(f.d);
            refine(cfg, f.d, f.cost, f.second, f.cm, f.cp).is_some()
        };
        pass::<SQ>(
            &mut s,
            &span,
            (left, right),
            r,
            true,
            &tex_r,
            window,
            accept,
        );
    }
    let span = Span {
        x_lo: g.x_lo,
        x_hi: g.x_hi,
        y_lo: g.y_lo,
        y_hi: g.y_hi,
    };
    let band = Window {
        d_lo: g.dmin,
        d_hi: g.dmax,
        dy_max: max_dy,
    };
    let accept = |x: usize, y: usize, f: &Found| {
        let Some(value) = refine(cfg, f.d, f.cost, f.second, f.cm, f.cp) else {
            return false;
        };
        if cfg.lr_check {
            let xr = (x as i64 - f.d as i64) as usize;
            let yr = (y as i64 + f.dy as i64) as usize;
            match right_raw[yr * w + xr] {
                Some(d_rl) if (d_rl - f.d).abs() <= 1 => {}
                _ => return false,
            }
        }
        let i = y * w + x;
        out.values[i] = value;
        out.valid[i] = true;
        out.cost[i] = cfg.cost.normalize(f.cost, cfg.block);
        out.dy[i] = f.dy as i8;
        true
    };
    pass::<SQ>(
        &mut s,
        &span,
        (left, right),
        r,
        false,
        tex,
        |_| band,
        accept,
    );
    out.evaluations = s.evaluations;
    out.shifted = s.shifted;
}
