//! AVX-512 kernel for [`super::nearest_neighbours`] (`vpopcntq`, trains transposed into blocks
//! of 8 so one vector holds 8 distances).

use super::{NearestNeighbours, TILE};
use crate::Descriptor;
use std::arch::x86_64::*;

const PAD: u64 = 1 << 20;

/// # Safety
/// The CPU must support AVX-512F and AVX-512 VPOPCNTDQ; `train` must be non-empty.
#[target_feature(enable = "avx512f,avx512vpopcntdq")]
pub(super) unsafe fn nn(query: &[Descriptor], train: &[Descriptor]) -> NearestNeighbours {
    let nb = train.len().div_ceil(8);
    // Transposed trains: block b, word k, lane l = train 8b + l.
    let mut tt = vec![0u64; nb * 32];
    let mut pad = vec![0u64; nb * 8];
    for b in 0..nb {
        for l in 0..8 {
            match train.get(8 * b + l) {
                Some(t) => (0..4).for_each(|k| tt[b * 32 + k * 8 + l] = t[k]),
                None => pad[b * 8 + l] = PAD,
            }
        }
    }
    let mut col_d = vec![u64::MAX; nb * 8];
    let mut col_i = vec![0u64; nb * 8];
    // Row state per query: best, best block, second-best (8 lanes each).
    let mut rs = vec![u64::MAX; query.len() * 24];
    for r in rs.chunks_exact_mut(24) {
        r[8..16].fill(0);
    }
    let tile_blocks = TILE / 8;
    for b0 in (0..nb).step_by(tile_blocks) {
        let b1e = (b0 + tile_blocks).min(nb);
        for (i, q) in query.iter().enumerate() {
            let st = rs.as_mut_ptr().add(i * 24) as *mut i64;
            let mut best = _mm512_loadu_epi64(st);
            let mut bidx = _mm512_loadu_epi64(st.add(8));
            let mut second = _mm512_loadu_epi64(st.add(16));
            let q0 = _mm512_set1_epi64(q[0] as i64);
            let q1 = _mm512_set1_epi64(q[1] as i64);
            let q2 = _mm512_set1_epi64(q[2] as i64);
            let q3 = _mm512_set1_epi64(q[3] as i64);
            let qi = _mm512_set1_epi64(i as i64);
            for b in b0..b1e {
                let t = tt.as_ptr().add(b * 32) as *const i64;
                let mut d = _mm512_popcnt_epi64(_mm512_xor_si512(q0, _mm512_loadu_epi64(t)));
                d = _mm512_add_epi64(
                    d,
                    _mm512_popcnt_epi64(_mm512_xor_si512(q1, _mm512_loadu_epi64(t.add(8)))),
                );
                d = _mm512_add_epi64(
                    d,
                    _mm512_popcnt_epi64(_mm512_xor_si512(q2, _mm512_loadu_epi64(t.add(16)))),
                );
                d = _mm512_add_epi64(
                    d,
                    _mm512_popcnt_epi64(_mm512_xor_si512(q3, _mm512_loadu_epi64(t.add(24)))),
                );
                d = _mm512_add_epi64(d, _mm512_loadu_epi64(pad.as_ptr().add(b * 8) as *const i64));
                let cdp = col_d.as_mut_ptr().add(b * 8) as *mut i64;
                let cip = col_i.as_mut_ptr().add(b * 8) as *mut i64;
                let cd = _mm512_loadu_epi64(cdp);
                let mc = _mm512_cmplt_epu64_mask(d, cd);
                _mm512_storeu_epi64(cdp, _mm512_min_epu64(d, cd));
                _mm512_storeu_epi64(cip, _mm512_mask_mov_epi64(_mm512_loadu_epi64(cip), mc, qi));
                let mr = _mm512_cmplt_epu64_mask(d, best);
                second = _mm512_min_epu64(second, _mm512_max_epu64(best, d));
                best = _mm512_min_epu64(best, d);
                bidx = _mm512_mask_mov_epi64(bidx, mr, _mm512_set1_epi64(b as i64));
            }
            _mm512_storeu_epi64(st, best);
            _mm512_storeu_epi64(st.add(8), bidx);
            _mm512_storeu_epi64(st.add(16), second);
        }
    }
    let rows = rs
        .chunks_exact(24)
        .map(|r| {
            let mut bl = 0;
            for l in 1..8 {
                let (d, j) = (r[l], r[8 + l] * 8 + l as u64);
                if d < r[bl] || (d == r[bl] && j < r[8 + bl] * 8 + bl as u64) {
                    bl = l;
                }
            }
            let mut d2 = r[16 + bl];
            for l in (0..8).filter(|&l| l != bl) {
                d2 = d2.min(r[l]);
            }
            let d2 = if d2 > 256 { u32::MAX } else { d2 as u32 };
            (r[bl] as u32, (r[8 + bl] * 8 + bl as u64) as usize, d2)
        })
        .collect();
    let cols = (0..train.len())
        .map(|j| (col_d[j] as u32, col_i[j] as usize))
        .collect();
    NearestNeighbours { rows, cols }
}
