//! Exact brute-force Hamming matching of binary descriptors (thesis §4.1.3).
//!
//! One pass over the query × train distance matrix, blocked for cache (all queries against a
//! tile of 512 trains), tracks per query the best and second-best distance and per train the
//! best query. Ties go to the smaller index. Filters, in order: mutual nearest neighbour
//! (cross-check), `distance ≤ max_distance` (thesis: 40 bits), Lowe ratio `d1 < ratio · d2`
//! (skipped when there is no second train).
//!
//! Kernels (identical results, ties included): portable (`u64::count_ones`), scalar with the
//! hardware `popcnt` instruction, AVX2 (trains transposed into nibble-split blocks of 32, one
//! `vpshufb` per nibble position with the query's `popcount(v ^ n)` table counts 32 trains,
//! 16-bit distance lanes; see `matching_avx2.rs`) and AVX-512 (`vpopcntq`, trains transposed into blocks of 8 so one vector holds 8 distances).
//! [`MatchBackend::Auto`] picks the fastest available at run time (AVX-512, then AVX2, then
//! `popcnt`); the build does not assume any target CPU.

use crate::{hamming, Descriptor, SlamError};

/// One correspondence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Match {
    /// Index into the query descriptors.
    pub query: usize,
    /// Index into the train descriptors.
    pub train: usize,
    /// Hamming distance (bits).
    pub distance: u32,
}

/// Matching filters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MatchConfig {
    /// Keep only mutual nearest neighbours.
    pub cross_check: bool,
    /// Largest accepted distance (bits).
    pub max_distance: u32,
    /// Lowe ratio: keep when `d1 < ratio · d2`.
    pub ratio: Option<f32>,
}

impl Default for MatchConfig {
    fn default() -> Self {
        MatchConfig {
            cross_check: true,
            max_distance: 40,
            ratio: None,
        }
    }
}

/// Distance kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MatchBackend {
    /// Fastest available.
    Auto,
    /// Plain Rust, any CPU.
    Portable,
    /// Scalar with the x86 `popcnt` instruction.
    Popcnt,
    /// AVX2 (per-query nibble lookup tables, 32 trains per vector).
    Avx2,
    /// AVX-512F + AVX-512 VPOPCNTDQ.
    Avx512,
}

impl MatchBackend {
    /// Whether this backend can run on the current CPU.
    pub fn available(self) -> bool {
        match self {
            MatchBackend::Auto | MatchBackend::Portable => true,
            #[cfg(target_arch = "x86_64")]
            MatchBackend::Popcnt => std::arch::is_x86_feature_detected!("popcnt"),
            #[cfg(target_arch = "x86_64")]
            MatchBackend::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            MatchBackend::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512vpopcntdq")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    fn resolve(self) -> MatchBackend {
        match self {
            MatchBackend::Auto => [
                MatchBackend::Avx512,
                MatchBackend::Avx2,
                MatchBackend::Popcnt,
            ]
            .into_iter()
            .find(|b| b.available())
            .unwrap_or(MatchBackend::Portable),
            b => b,
        }
    }
}

/// Nearest-neighbour tables of one pass.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NearestNeighbours {
    /// Per query: (best distance, best train, second-best distance or `u32::MAX`).
    pub rows: Vec<(u32, usize, u32)>,
    /// Per train: (best distance, best query).
    pub cols: Vec<(u32, usize)>,
}

const TILE: usize = 512;

/// Matches `query` against `train` with the fastest kernel.
pub fn match_descriptors(
    query: &[Descriptor],
    train: &[Descriptor],
    cfg: &MatchConfig,
) -> Vec<Match> {
    let nn = nearest_neighbours(query, train, MatchBackend::Auto).unwrap_or_else(|_| {
        nearest_neighbours(query, train, MatchBackend::Portable).unwrap_or(NearestNeighbours {
            rows: Vec::new(),
            cols: Vec::new(),
        })
    });
    filter(&nn, cfg)
}

/// Matches with an explicit kernel; errors when the CPU lacks it.
pub fn match_descriptors_with(
    query: &[Descriptor],
    train: &[Descriptor],
    cfg: &MatchConfig,
    backend: MatchBackend,
) -> Result<Vec<Match>, SlamError> {
    Ok(filter(&nearest_neighbours(query, train, backend)?, cfg))
}

/// Applies the filters of `cfg` to nearest-neighbour tables.
pub fn filter(nn: &NearestNeighbours, cfg: &MatchConfig) -> Vec<Match> {
    if nn.cols.is_empty() {
        return Vec::new();
    }
    nn.rows
        .iter()
        .enumerate()
        .filter_map(|(i, &row)| accept(i, row, nn.cols[row.1].1, cfg))
        .collect()
}

/// The filters of `cfg` on query `i`'s row (best distance, best train, second-best distance),
/// where `train_best_query` is the best query of that train (for the cross-check).
pub(crate) fn accept(
    i: usize,
    (d1, j, d2): (u32, usize, u32),
    train_best_query: usize,
    cfg: &MatchConfig,
) -> Option<Match> {
    if cfg.cross_check && train_best_query != i {
        return None;
    }
    if d1 > cfg.max_distance {
        return None;
    }
    if let Some(r) = cfg.ratio {
        if d2 != u32::MAX && (d1 as f32) >= r * d2 as f32 {
            return None;
        }
    }
    Some(Match {
        query: i,
        train: j,
        distance: d1,
    })
}

/// Best/second-best per query and best per train in one blocked pass.
pub fn nearest_neighbours(
    query: &[Descriptor],
    train: &[Descriptor],
    backend: MatchBackend,
) -> Result<NearestNeighbours, SlamError> {
    let backend = backend.resolve();
    if !backend.available() {
        return Err(SlamError::InvalidParameter {
            name: "backend",
            reason: format!("{backend:?} is not supported by this CPU"),
        });
    }
    if train.is_empty() {
        return Ok(NearestNeighbours {
            rows: Vec::new(),
            cols: Vec::new(),
        });
    }
    Ok(match backend {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: availability checked above.
        MatchBackend::Avx512 => unsafe { avx512::nn(query, train) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: availability checked above; `train` is non-empty.
        MatchBackend::Avx2 => unsafe { avx2::nn(query, train) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: availability checked above.
        MatchBackend::Popcnt => unsafe { nn_popcnt(query, train) },
        _ => nn_scalar(query, train),
    })
}

#[inline(always)]
fn nn_scalar(query: &[Descriptor], train: &[Descriptor]) -> NearestNeighbours {
    let mut rows = vec![(u32::MAX, 0usize, u32::MAX); query.len()];
    let mut cols = vec![(u32::MAX, 0usize); train.len()];
    for t0 in (0..train.len()).step_by(TILE) {
        let tile = &train[t0..(t0 + TILE).min(train.len())];
        let ctile = &mut cols[t0..t0 + tile.len()];
        for (i, (q, row)) in query.iter().zip(rows.iter_mut()).enumerate() {
            let (mut b1, mut bj, mut b2) = *row;
            for (jj, (t, c)) in tile.iter().zip(ctile.iter_mut()).enumerate() {
                let d = hamming(q, t);
                if d < b1 {
                    b2 = b1;
                    b1 = d;
                    bj = t0 + jj;
                } else if d < b2 {
                    b2 = d;
                }
                if d < c.0 {
                    *c = (d, i);
                }
            }
            *row = (b1, bj, b2);
        }
    }
    NearestNeighbours { rows, cols }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "popcnt")]
unsafe fn nn_popcnt(query: &[Descriptor], train: &[Descriptor]) -> NearestNeighbours {
    nn_scalar(query, train)
}

#[cfg(target_arch = "x86_64")]
#[path = "matching_avx2.rs"]
mod avx2;

#[cfg(target_arch = "x86_64")]
#[path = "matching_avx512.rs"]
mod avx512;
