//! AVX2 kernel for [`super::nearest_neighbours`] (no vector popcount needed).
//!
//! Trains are transposed at byte level into blocks of 32 and split into nibbles: block `b`,
//! nibble position `p` (0..32 the low nibbles of the 32 descriptor bytes, 32..64 the high ones),
//! byte `s` = that nibble of train `32b + s`. The query nibble `v` at position `p` is the same
//! for the whole vector, so one `vpshufb` with the table `popcount(v ^ n)` counts the differing
//! bits of 32 trains at once (no XOR, no masks). Counts are summed per byte over 32 positions
//! (≤ 128), widened to 16 bits, and the two halves added: 32 distances per block. Each table
//! load serves a group of `G` blocks (`QN` queries can share each train load; on Zen 3 one query
//! and 8 blocks measured fastest: 15.6 ms for the 5.5k × 5.4k bench vs 18.6 ms for 2 queries ×
//! 4 blocks). The storage is 32-byte aligned: split loads made the same kernel 20.9 ms.
//! Per lane the query keeps best / best block / second best (strict `<`, ties keep the smaller
//! block), per train the column minimum is updated with strict `<` in query order, and the lanes
//! are merged like the AVX-512 kernel, so the tables are identical to the scalar ones. Queries and trains are processed in chunks of 2¹⁶ (16-bit indices) whose
//! tables are merged with the scalar semantics.

use super::NearestNeighbours;
use crate::Descriptor;
use std::arch::x86_64::*;

/// Added to the distances of padding trains (real distances are ≤ 256).
const PAD: i16 = 0x2000;
/// "No distance yet" (compares are signed 16-bit).
const NONE: i16 = i16::MAX;
/// Blocks (of 32 trains) per group sharing one table load (8 accumulators in registers).
const G: usize = 8;
/// Queries sharing each train load.
const QN: usize = 1;
/// Chunk size for queries and trains (indices stored in 16 bits).
const CHUNK: usize = 1 << 16;

/// # Safety
/// The CPU must support AVX2; `train` must be non-empty.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn nn(query: &[Descriptor], train: &[Descriptor]) -> NearestNeighbours {
    let mut rows = vec![(u32::MAX, 0usize, u32::MAX); query.len()];
    let mut cols = vec![(u32::MAX, 0usize); train.len()];
    for t0 in (0..train.len()).step_by(CHUNK) {
        let tc = &train[t0..(t0 + CHUNK).min(train.len())];
        for q0 in (0..query.len()).step_by(CHUNK) {
            let qc = &query[q0..(q0 + CHUNK).min(query.len())];
            let nn = chunk(qc, tc);
            for (a, &(d1, j, d2)) in rows[q0..].iter_mut().zip(&nn.rows) {
                let second = a.2.min(d2).min(a.0.max(d1));
                *a = if d1 < a.0 {
                    (d1, t0 + j, second)
                } else {
                    (a.0, a.1, second)
                };
            }
            for (c, &(d, i)) in cols[t0..].iter_mut().zip(&nn.cols) {
                if d < c.0 {
                    *c = (d, q0 + i);
                }
            }
        }
    }
    NearestNeighbours { rows, cols }
}

/// Nibble `p` (0..64) of a descriptor: low nibbles of bytes 0..32, then high nibbles.
fn nibble(d: &Descriptor, p: usize) -> u8 {
    let byte = (d[p % 32 / 8] >> (8 * (p % 8))) as u8;
    if p < 32 {
        byte & 15
    } else {
        byte >> 4
    }
}

/// Byte of a block (= train offset) held by lane `m` of 16-bit half `h` after the unpacks.
fn byte_of(h: usize, m: usize) -> usize {
    (m & 7) + 8 * h + 16 * (m >> 3)
}

/// One chunk: ≤ 2¹⁶ queries, 1..=2¹⁶ trains.
#[target_feature(enable = "avx2")]
unsafe fn chunk(query: &[Descriptor], train: &[Descriptor]) -> NearestNeighbours {
    let nb = train.len().div_ceil(32).div_ceil(G) * G;
    let mut tt = vec![A32([0u8; 32]); nb * 64];
    for (j, t) in train.iter().enumerate() {
        for p in 0..64 {
            tt[j / 32 * 64 + p].0[j % 32] = nibble(t, p);
        }
    }
    // Per block: two halves of 16 lanes (16-bit), in unpack order.
    let mut pad = vec![0i16; nb * 32];
    for (k, v) in pad.iter_mut().enumerate() {
        let (b, h, m) = (k / 32, k / 16 % 2, k % 16);
        if 32 * b + byte_of(h, m) >= train.len() {
            *v = PAD;
        }
    }
    let tabs: [A32<[u8; 32]>; 16] =
        std::array::from_fn(|v| A32(std::array::from_fn(|n| (v ^ (n % 16)).count_ones() as u8)));
    let qn: Vec<[u8; 64]> = query
        .iter()
        .map(|q| std::array::from_fn(|p| nibble(q, p)))
        .collect();
    let mut col_d = vec![NONE; nb * 32];
    let mut col_i = vec![0i16; nb * 32];
    // Row state per query: best, second, best block (2 × 16 lanes each).
    let mut rs = vec![NONE; query.len() * 96];
    for r in rs.chunks_exact_mut(96) {
        r[64..].fill(0);
    }
    let st = State {
        tt: &tt,
        pad: &pad,
        tabs: &tabs,
        qn: &qn,
    };
    for g0 in (0..nb).step_by(G) {
        let mut i = 0;
        while i + QN <= query.len() {
            st.group::<QN>(g0, i, &mut rs, &mut col_d, &mut col_i);
            i += QN;
        }
        while i < query.len() {
            st.group::<1>(g0, i, &mut rs, &mut col_d, &mut col_i);
            i += 1;
        }
    }
    let rows = rs
        .chunks_exact(96)
        .map(|r| {
            let lane = |k: usize| {
                (
                    r[k],
                    32 * (r[64 + k] as u16 as usize) + byte_of(k / 16, k % 16),
                )
            };
            let mut bl = 0;
            for k in 1..32 {
                if lane(k) < lane(bl) {
                    bl = k;
                }
            }
            let mut d2 = r[32 + bl];
            for k in (0..32).filter(|&k| k != bl) {
                d2 = d2.min(r[k]);
            }
            let d2 = if d2 > 256 { u32::MAX } else { d2 as u32 };
            (r[bl] as u32, lane(bl).1, d2)
        })
        .collect();
    let cols = (0..train.len())
        .map(|j| {
            let s = j % 32;
            let k = j / 32 * 32 + 16 * ((s >> 3) & 1) + (s & 7) + 8 * (s >> 4);
            let d = if col_d[k] > 256 {
                u32::MAX
            } else {
                col_d[k] as u32
            };
            (d, col_i[k] as u16 as usize)
        })
        .collect();
    NearestNeighbours { rows, cols }
}

/// 32-byte aligned vector storage (256-bit loads must not split cache lines).
#[derive(Clone, Copy)]
#[repr(C, align(32))]
struct A32<T>(T);

struct State<'a> {
    tt: &'a [A32<[u8; 32]>],
    pad: &'a [i16],
    tabs: &'a [A32<[u8; 32]>; 16],
    qn: &'a [[u8; 64]],
}

impl State<'_> {
    /// Queries `i..i + Q` against blocks `g0..g0 + G`.
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn group<const Q: usize>(
        &self,
        g0: usize,
        i: usize,
        rs: &mut [i16],
        col_d: &mut [i16],
        col_i: &mut [i16],
    ) {
        let z = _mm256_setzero_si256();
        let mut d = [[[z; 2]; G]; Q];
        let qa: [&[u8; 64]; Q] = std::array::from_fn(|a| &self.qn[i + a]);
        for half in 0..2 {
            let mut acc = [[z; G]; Q];
            for p in 32 * half..32 * half + 32 {
                let tab: [__m256i; Q] = std::array::from_fn(|a| {
                    let v = qa[a][p & 63] as usize & 15;
                    _mm256_load_si256(self.tabs[v].0.as_ptr() as *const __m256i)
                });
                for g in 0..G {
                    let t = _mm256_load_si256(
                        self.tt.as_ptr().add((g0 + g) * 64 + p) as *const __m256i
                    );
                    for (acc_a, &tab_a) in acc.iter_mut().zip(&tab) {
                        acc_a[g] = _mm256_add_epi8(acc_a[g], _mm256_shuffle_epi8(tab_a, t));
                    }
                }
            }
            for (d_a, acc_a) in d.iter_mut().zip(&acc) {
                for (d_ag, &acc_ag) in d_a.iter_mut().zip(acc_a) {
                    d_ag[0] = _mm256_add_epi16(d_ag[0], _mm256_unpacklo_epi8(acc_ag, z));
                    d_ag[1] = _mm256_add_epi16(d_ag[1], _mm256_unpackhi_epi8(acc_ag, z));
                }
            }
        }
        for g in 0..G {
            for h in 0..2 {
                let k = ((g0 + g) * 2 + h) * 16;
                let pv = _mm256_loadu_si256(self.pad.as_ptr().add(k) as *const __m256i);
                let cdp = col_d.as_mut_ptr().add(k) as *mut __m256i;
                let cip = col_i.as_mut_ptr().add(k) as *mut __m256i;
                let mut cd = _mm256_loadu_si256(cdp);
                let mut ci = _mm256_loadu_si256(cip);
                for (a, da) in d.iter().enumerate() {
                    let dv = _mm256_add_epi16(da[g][h], pv);
                    let mc = _mm256_cmpgt_epi16(cd, dv);
                    cd = _mm256_min_epi16(cd, dv);
                    ci = _mm256_blendv_epi8(ci, _mm256_set1_epi16((i + a) as u16 as i16), mc);
                    let r = rs.as_mut_ptr().add((i + a) * 96 + h * 16) as *mut __m256i;
                    let best = _mm256_loadu_si256(r);
                    let second = _mm256_loadu_si256(r.add(2));
                    let bidx = _mm256_loadu_si256(r.add(4));
                    let mr = _mm256_cmpgt_epi16(best, dv);
                    _mm256_storeu_si256(r, _mm256_min_epi16(best, dv));
                    _mm256_storeu_si256(
                        r.add(2),
                        _mm256_min_epi16(second, _mm256_max_epi16(best, dv)),
                    );
                    let bb = _mm256_set1_epi16((g0 + g) as u16 as i16);
                    _mm256_storeu_si256(r.add(4), _mm256_blendv_epi8(bidx, bb, mr));
                }
                _mm256_storeu_si256(cdp, cd);
                _mm256_storeu_si256(cip, ci);
            }
        }
    }
}
