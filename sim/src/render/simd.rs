//! AVX2 kernels of the ray-batch passes, eight rays per instruction: the wall faces of a run
//! ([`super::walls::Run::faces`]) and the floor and ceiling ([`super::batch::RayBatch::planes`]).
//!
//! Written with intrinsics because the compiler turns the per-lane "take this hit" updates of
//! the portable loops into masked stores (slow on AMD cores) or leaves them scalar. Each lane
//! evaluates exactly the IEEE f32 expressions of the portable lane code, in the same order
//! (`_CMP_*_OQ` for `<`/`>`, `_CMP_NGT_UQ` for `!(a > b)`, the sign bit cleared for `abs`), and
//! blends the results in where the lane takes the hit, so the values are bit-identical to it
//! (tests below). Callers process the first `8·⌊n/8⌋` lanes here and the rest with the portable
//! lane code.

use super::trace::FramePlanes;
use super::walls::Run;
use crate::world::visibility::FaceRel;
use std::arch::x86_64::*;

/// The hit fields of lanes `k..k + 8` of a run.
struct Lanes {
    t: __m256,
    m: __m256i,
    u: __m256,
    v: __m256,
    c: __m256,
}

impl Lanes {
    /// Loads lanes `k..k + 8`.
    ///
    /// # Safety
    /// `k + 8 <= run.t.len()` (every field of a run has that length).
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn load(run: &Run<'_>, k: usize) -> Lanes {
        // SAFETY: k + 8 ≤ len for every field (caller).
        unsafe {
            Lanes {
                t: _mm256_loadu_ps(run.t.as_ptr().add(k)),
                m: _mm256_loadu_si256(run.material.as_ptr().add(k).cast()),
                u: _mm256_loadu_ps(run.u.as_ptr().add(k)),
                v: _mm256_loadu_ps(run.v.as_ptr().add(k)),
                c: _mm256_loadu_ps(run.cos.as_ptr().add(k)),
            }
        }
    }

    /// `new` where `take` (all ones), `self` elsewhere.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn blend(self, new: Lanes, take: __m256) -> Lanes {
        Lanes {
            t: _mm256_blendv_ps(self.t, new.t, take),
            m: _mm256_blendv_epi8(self.m, new.m, _mm256_castps_si256(take)),
            u: _mm256_blendv_ps(self.u, new.u, take),
            v: _mm256_blendv_ps(self.v, new.v, take),
            c: _mm256_blendv_ps(self.c, new.c, take),
        }
    }

    /// Stores lanes `k..k + 8`.
    ///
    /// # Safety
    /// As [`Lanes::load`].
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn store(self, run: &mut Run<'_>, k: usize) {
        // SAFETY: k + 8 ≤ len for every field (caller).
        unsafe {
            _mm256_storeu_ps(run.t.as_mut_ptr().add(k), self.t);
            _mm256_storeu_si256(run.material.as_mut_ptr().add(k).cast(), self.m);
            _mm256_storeu_ps(run.u.as_mut_ptr().add(k), self.u);
            _mm256_storeu_ps(run.v.as_mut_ptr().add(k), self.v);
            _mm256_storeu_ps(run.cos.as_mut_ptr().add(k), self.c);
        }
    }
}

/// |x| (sign bit cleared, as `f32::abs`).
#[inline]
#[target_feature(enable = "avx2")]
fn abs8(x: __m256) -> __m256 {
    _mm256_andnot_ps(_mm256_set1_ps(-0.0), x)
}

/// One face of [`Run::faces`] on lanes `0..8·⌊n/8⌋` of the run; returns that lane count.
#[target_feature(enable = "avx2")]
pub(super) fn face(run: &mut Run<'_>, f: &FaceRel, cz: f32) -> usize {
    let n8 = run.t.len() / 8 * 8;
    let (e0, e1, fk) = (
        _mm256_set1_ps(f.e[0]),
        _mm256_set1_ps(f.e[1]),
        _mm256_set1_ps(f.k),
    );
    let (zero, one, inf) = (
        _mm256_setzero_ps(),
        _mm256_set1_ps(1.0),
        _mm256_set1_ps(f32::INFINITY),
    );
    let (ncz, czv, top) = (
        _mm256_set1_ps(-cz),
        _mm256_set1_ps(cz),
        _mm256_set1_ps(f.top),
    );
    let (a0, a1) = (_mm256_set1_ps(f.a[0]), _mm256_set1_ps(f.a[1]));
    let (u0, len, height) = (
        _mm256_set1_ps(f.u0),
        _mm256_set1_ps(f.len),
        _mm256_set1_ps(f.height),
    );
    let (n0, n1) = (_mm256_set1_ps(f.n[0]), _mm256_set1_ps(f.n[1]));
    let material = _mm256_set1_epi32(f.material as i32);
    let one_i = _mm256_set1_epi32(1);
    for k in (0..n8).step_by(8) {
        // SAFETY: k + 8 ≤ n8 ≤ the length of every field of the run.
        let (x, y, z, done) = unsafe {
            (
                _mm256_loadu_ps(run.dx.as_ptr().add(k)),
                _mm256_loadu_ps(run.dy.as_ptr().add(k)),
                _mm256_loadu_ps(run.dz.as_ptr().add(k)),
                _mm256_loadu_si256(run.done.as_ptr().add(k).cast()),
            )
        };
        let den = _mm256_sub_ps(_mm256_mul_ps(x, e1), _mm256_mul_ps(y, e0));
        let inv = _mm256_div_ps(one, den);
        let tf = _mm256_mul_ps(fk, inv);
        let valid = _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_GT_OQ>(tf, zero),
            _mm256_cmp_ps::<_CMP_LT_OQ>(tf, inf),
        );
        let zf = _mm256_mul_ps(tf, z);
        let below = _mm256_cmp_ps::<_CMP_LT_OQ>(zf, ncz);
        let not_above = _mm256_cmp_ps::<_CMP_NGT_UQ>(zf, top);
        let accept = _mm256_andnot_ps(below, _mm256_and_ps(valid, not_above));
        let sinks = _mm256_and_ps(
            _mm256_and_ps(valid, below),
            _mm256_cmp_ps::<_CMP_LT_OQ>(z, zero),
        );
        let settled = _mm256_or_ps(accept, sinks);
        let open = _mm256_castsi256_ps(_mm256_cmpeq_epi32(done, _mm256_setzero_si256()));
        let take = _mm256_and_ps(open, accept);
        let s = _mm256_mul_ps(
            _mm256_sub_ps(_mm256_mul_ps(a0, y), _mm256_mul_ps(a1, x)),
            inv,
        );
        let new = Lanes {
            t: tf,
            m: material,
            u: _mm256_add_ps(u0, _mm256_mul_ps(s, len)),
            v: _mm256_sub_ps(height, _mm256_add_ps(czv, zf)),
            c: abs8(_mm256_add_ps(_mm256_mul_ps(n0, x), _mm256_mul_ps(n1, y))),
        };
        let done = _mm256_or_si256(done, _mm256_and_si256(_mm256_castps_si256(settled), one_i));
        // SAFETY: as above.
        unsafe {
            Lanes::load(run, k).blend(new, take).store(run, k);
            _mm256_storeu_si256(run.done.as_mut_ptr().add(k).cast(), done);
        }
    }
    n8
}

/// The floor and (if any) ceiling pass of [`super::batch::RayBatch::planes`] on lanes
/// `0..8·⌊n/8⌋` of `run`; returns that lane count.
#[target_feature(enable = "avx2")]
pub(super) fn planes(run: &mut Run<'_>, p: &FramePlanes) -> usize {
    let n8 = run.t.len() / 8 * 8;
    let zero = _mm256_setzero_ps();
    let (cx, cy) = (_mm256_set1_ps(p.cxy[0]), _mm256_set1_ps(p.cxy[1]));
    let ncz = _mm256_set1_ps(-p.cz);
    let floor_m = _mm256_set1_epi32(p.floor_material as i32);
    let sign = _mm256_set1_ps(-0.0);
    for k in (0..n8).step_by(8) {
        // SAFETY: k + 8 ≤ n8 ≤ the length of every field of the run.
        let (x, y, z) = unsafe {
            (
                _mm256_loadu_ps(run.dx.as_ptr().add(k)),
                _mm256_loadu_ps(run.dy.as_ptr().add(k)),
                _mm256_loadu_ps(run.dz.as_ptr().add(k)),
            )
        };
        // SAFETY: as above.
        let old = unsafe { Lanes::load(run, k) };
        let tf = _mm256_div_ps(ncz, z);
        let take = _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_LT_OQ>(z, zero),
            _mm256_cmp_ps::<_CMP_LT_OQ>(tf, old.t),
        );
        let new = Lanes {
            t: tf,
            m: floor_m,
            u: _mm256_add_ps(cx, _mm256_mul_ps(tf, x)),
            v: _mm256_xor_ps(_mm256_add_ps(cy, _mm256_mul_ps(tf, y)), sign),
            c: _mm256_xor_ps(z, sign),
        };
        let mut cur = old.blend(new, take);
        if let Some((h, mat)) = p.ceiling {
            let tc = _mm256_div_ps(_mm256_set1_ps(h), z);
            let take = _mm256_and_ps(
                _mm256_cmp_ps::<_CMP_GT_OQ>(z, zero),
                _mm256_cmp_ps::<_CMP_LT_OQ>(tc, cur.t),
            );
            let new = Lanes {
                t: tc,
                m: _mm256_set1_epi32(mat as i32),
                u: _mm256_add_ps(cx, _mm256_mul_ps(tc, x)),
                v: _mm256_add_ps(cy, _mm256_mul_ps(tc, y)),
                c: z,
            };
            cur = cur.blend(new, take);
        }
        // SAFETY: as above.
        unsafe { cur.store(run, k) };
    }
    n8
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::batch::plane_lanes;

    /// Direction and hit arrays of `n` pseudo-random rays (some horizontal, some vertical).
    struct Rays {
        d: [Vec<f32>; 3],
        t: Vec<f32>,
        m: Vec<u32>,
        uvc: [Vec<f32>; 3],
        done: Vec<u32>,
    }

    impl Rays {
        fn new(n: usize, seed: u64) -> Rays {
            let mut s = seed;
            let mut rnd = move || {
                s = s
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                (s >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
            };
            let mut d = [vec![], vec![], vec![]];
            let mut t = vec![];
            for k in 0..n {
                let mut r = [rnd(), rnd(), 0.6 * rnd()];
                match k % 13 {
                    0 => r[2] = 0.0,
                    1 => r = [0.0, 0.0, -1.0],
                    2 => r = [0.0, 0.0, 1.0],
                    _ => {}
                }
                (0..3).for_each(|i| d[i].push(r[i]));
                t.push(if k % 3 == 0 {
                    f32::INFINITY
                } else {
                    4.0 * rnd().abs()
                });
            }
            Rays {
                d,
                t,
                m: (0..n as u32).collect(),
                uvc: [vec![0.5; n], vec![-0.5; n], vec![1.0; n]],
                done: (0..n).map(|k| u32::from(k % 7 == 0)).collect(),
            }
        }

        fn run(&mut self) -> Run<'_> {
            let [dx, dy, dz] = &self.d;
            let [u, v, c] = &mut self.uvc;
            Run {
                dx,
                dy,
                dz,
                t: &mut self.t,
                material: &mut self.m,
                u,
                v,
                cos: c,
                done: &mut self.done,
            }
        }

        fn bits(&self) -> Vec<[u32; 6]> {
            (0..self.t.len())
                .map(|k| {
                    [self.t[k], self.uvc[0][k], self.uvc[1][k], self.uvc[2][k]]
                        .map(f32::to_bits)
                        .into_iter()
                        .chain([self.m[k], self.done[k]])
                        .collect::<Vec<_>>()
                        .try_into()
                        .expect("6")
                })
                .collect()
        }
    }

    #[test]
    fn kernels_equal_the_portable_lanes_bit_for_bit() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let faces = [
            ([1.0, -0.5], [-0.3, 2.0]),
            ([-2.0, 0.1], [0.0, -1.5]),
            ([0.2, 0.9], [1.0, 0.0]),
        ]
        .map(|(a, e): ([f32; 2], [f32; 2])| FaceRel {
            a,
            e,
            k: a[0] * e[1] - a[1] * e[0],
            top: 0.45,
            len: e[0].hypot(e[1]),
            u0: 0.3,
            height: 0.7,
            material: 9,
            n: [-e[1] / e[0].hypot(e[1]), e[0] / e[0].hypot(e[1])],
        });
        for n in [5, 8, 61, 400] {
            let (mut a, mut b) = (Rays::new(n, n as u64), Rays::new(n, n as u64));
            for f in &faces {
                a.run().face_lanes(f, 0.25, 0);
                let mut run = b.run();
                // SAFETY: the CPU supports AVX2 (checked above).
                let k0 = unsafe { face(&mut run, f, 0.25) };
                run.face_lanes(f, 0.25, k0);
                assert_eq!(a.bits(), b.bits(), "faces, n = {n}");
            }
            assert!(n < 400 || a.m.contains(&9), "some lanes take a face");
            for ceiling in [None, Some((1.1, 4))] {
                let p = FramePlanes {
                    cz: 0.25,
                    cxy: [0.3, -1.2],
                    floor_material: 2,
                    ceiling,
                };
                plane_lanes(&mut a.run(), &p, 0);
                let mut run = b.run();
                // SAFETY: as above.
                let k0 = unsafe { planes(&mut run, &p) };
                plane_lanes(&mut run, &p, k0);
                assert_eq!(a.bits(), b.bits(), "planes, n = {n}");
            }
        }
    }
}
