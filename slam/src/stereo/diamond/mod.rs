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
//! - with two block rows (one in, one out: `Blocks::cost_down` of [`super::cost`]) when the pixel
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
//!
//! Files: `search` (the LDSP/SDSP search of one pixel), `line` (the same search for a one-row
//! window, with the reference block fixed per pixel — its entering and leaving rows preloaded,
//! so a two-row update is one SSE2 difference), `table` (the cost table and the incremental
//! costs), `rows` (one raster row with its predictors and the reseed), `matcher` (both
//! references and the left–right check).

mod line;
mod matcher;
mod probe;
mod rows;
mod search;
mod table;
#[cfg(test)]
mod tests;

pub(crate) use matcher::match_diamond;

/// The candidate window: d ∈ [d_lo, d_hi), |dy| ≤ dy_max.
#[derive(Clone, Copy)]
struct Window {
    d_lo: i32,
    d_hi: i32,
    dy_max: i32,
}

impl Window {
    /// Whether candidate (d, dy) lies in the window.
    #[inline]
    fn contains(&self, (d, dy): (i32, i32)) -> bool {
        d >= self.d_lo && d < self.d_hi && dy.abs() <= self.dy_max
    }
}
