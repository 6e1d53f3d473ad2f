use super::super::matching::*;
use crate::{hamming, Descriptor};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_descs(n: usize, rng: &mut ChaCha8Rng) -> Vec<Descriptor> {
    (0..n)
        .map(|_| [rng.random(), rng.random(), rng.random(), rng.random()])
        .collect()
}

/// Flips `k` random bits.
fn perturb(d: &Descriptor, k: usize, rng: &mut ChaCha8Rng) -> Descriptor {
    let mut o = *d;
    for _ in 0..k {
        let b = rng.random_range(0..256usize);
        o[b / 64] ^= 1 << (b % 64);
    }
    o
}

/// O(n²) reference with the same definitions (ties to the smaller index).
fn naive(q: &[Descriptor], t: &[Descriptor], cfg: &MatchConfig) -> Vec<Match> {
    let best_of = |d: &Descriptor, set: &[Descriptor]| {
        let mut v: Vec<(u32, usize)> = set
            .iter()
            .enumerate()
            .map(|(j, s)| (hamming(d, s), j))
            .collect();
        v.sort();
        v
    };
    let mut out = Vec::new();
    for (i, d) in q.iter().enumerate() {
        let v = best_of(d, t);
        let Some(&(d1, j)) = v.first() else { continue };
        if cfg.cross_check && best_of(&t[j], q)[0].1 != i {
            continue;
        }
        if d1 > cfg.max_distance {
            continue;
        }
        if let (Some(r), Some(&(d2, _))) = (cfg.ratio, v.get(1)) {
            if d1 as f32 >= r * d2 as f32 {
                continue;
            }
        }
        out.push(Match {
            query: i,
            train: j,
            distance: d1,
        });
    }
    out
}

fn backends() -> Vec<MatchBackend> {
    [
        MatchBackend::Auto,
        MatchBackend::Portable,
        MatchBackend::Popcnt,
        MatchBackend::Avx2,
        MatchBackend::Avx512,
    ]
    .into_iter()
    .filter(|b| b.available())
    .collect()
}

#[test]
fn equals_naive_reference_on_random_and_structured_sets() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for (nq, nt) in [(1, 1), (3, 1), (1, 7), (37, 53), (300, 700), (530, 1100)] {
        let q = random_descs(nq, &mut rng);
        // Half the trains are noisy copies of queries, so there are real matches and ties.
        let t: Vec<Descriptor> = (0..nt)
            .map(|j| {
                if j % 2 == 0 {
                    perturb(&q[j % nq], rng.random_range(0..30), &mut rng)
                } else {
                    random_descs(1, &mut rng)[0]
                }
            })
            .collect();
        let cfgs = [
            MatchConfig {
                cross_check: true,
                max_distance: 40,
                ratio: None,
            },
            MatchConfig {
                cross_check: false,
                max_distance: 256,
                ratio: None,
            },
            MatchConfig {
                cross_check: false,
                max_distance: 256,
                ratio: Some(0.8),
            },
            MatchConfig {
                cross_check: true,
                max_distance: 20,
                ratio: Some(0.7),
            },
        ];
        for cfg in &cfgs {
            let want = naive(&q, &t, cfg);
            for b in backends() {
                assert_eq!(
                    match_descriptors_with(&q, &t, cfg, b).unwrap(),
                    want,
                    "{nq}x{nt} {b:?} {cfg:?}"
                );
            }
            assert_eq!(match_descriptors(&q, &t, cfg), want);
        }
        let nn = nearest_neighbours(&q, &t, MatchBackend::Portable).unwrap();
        for b in backends() {
            assert_eq!(nearest_neighbours(&q, &t, b).unwrap(), nn);
        }
    }
    assert!(match_descriptors(&[], &random_descs(3, &mut rng), &MatchConfig::default()).is_empty());
    assert!(match_descriptors(&random_descs(3, &mut rng), &[], &MatchConfig::default()).is_empty());
}

#[test]
fn cross_check_distance_and_ratio_filters() {
    let z = [0u64; 4];
    let bits = |n: u32| -> Descriptor {
        let mut d = [0u64; 4];
        for b in 0..n as usize {
            d[b / 64] |= 1 << (b % 64);
        }
        d
    };
    // Queries 0 and 1 both prefer train 0; train 0 prefers query 0 -> query 1 is not mutual.
    let q = vec![z, bits(3), bits(200)];
    let t = vec![bits(1), bits(100), bits(199)];
    let open = MatchConfig {
        cross_check: false,
        max_distance: 256,
        ratio: None,
    };
    let m = match_descriptors(&q, &t, &open);
    assert_eq!(
        m.iter()
            .map(|m| (m.query, m.train, m.distance))
            .collect::<Vec<_>>(),
        vec![(0, 0, 1), (1, 0, 2), (2, 2, 1)]
    );
    let cc = match_descriptors(
        &q,
        &t,
        &MatchConfig {
            cross_check: true,
            ..open
        },
    );
    assert_eq!(cc.iter().map(|m| m.query).collect::<Vec<_>>(), vec![0, 2]);
    let md = match_descriptors(
        &q,
        &t,
        &MatchConfig {
            max_distance: 1,
            ..open
        },
    );
    assert_eq!(md.iter().map(|m| m.query).collect::<Vec<_>>(), vec![0, 2]);
    // Query 1: d1 = 2 (train 0), d2 = 97 (train 1); ratio 0.02 rejects it (2 ≥ 1.94), 0.03 keeps.
    let tight = match_descriptors(
        &q,
        &t,
        &MatchConfig {
            ratio: Some(0.02),
            ..open
        },
    );
    assert!(tight.iter().all(|m| m.query != 1));
    let loose = match_descriptors(
        &q,
        &t,
        &MatchConfig {
            ratio: Some(0.03),
            ..open
        },
    );
    assert!(loose.iter().any(|m| m.query == 1));
    // Equal best and second best (d1 = d2) is ambiguous and rejected by any ratio ≤ 1.
    let amb = match_descriptors(
        &[z],
        &[bits(5), bits(5)],
        &MatchConfig {
            ratio: Some(1.0),
            ..open
        },
    );
    assert!(amb.is_empty());
}

/// A pool of 6 descriptors with many equal pairwise distances (zero, all ones, single bits,
/// a random one and its complement), so exact ties between trains and between queries abound.
fn tie_pool(rng: &mut ChaCha8Rng) -> Vec<Descriptor> {
    let r: Descriptor = random_descs(1, rng)[0];
    vec![
        [0; 4],
        [u64::MAX; 4],
        [1, 0, 0, 0],
        [0, 0, 0, 1 << 63],
        r,
        r.map(|w| !w),
    ]
}

/// `n` descriptors: from the tie pool (`mode` 0), noisy pool copies (1), or random (2).
fn draw(n: usize, mode: u32, pool: &[Descriptor], rng: &mut ChaCha8Rng) -> Vec<Descriptor> {
    (0..n)
        .map(|_| {
            let p = pool[rng.random_range(0..pool.len())];
            match mode {
                0 => p,
                1 => perturb(&p, rng.random_range(0..3), rng),
                _ => random_descs(1, rng)[0],
            }
        })
        .collect()
}

#[test]
fn avx2_is_available_on_avx2_cpus() {
    #[cfg(target_arch = "x86_64")]
    assert_eq!(
        MatchBackend::Avx2.available(),
        std::arch::is_x86_feature_detected!("avx2")
    );
    #[cfg(not(target_arch = "x86_64"))]
    assert!(!MatchBackend::Avx2.available());
    if !MatchBackend::Avx2.available() {
        assert!(nearest_neighbours(&[[0; 4]], &[[0; 4]], MatchBackend::Avx2).is_err());
    }
}

#[test]
fn avx2_tables_equal_portable_exactly_with_ties() {
    if !MatchBackend::Avx2.available() {
        return;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(20);
    let sizes = [0, 1, 7, 8, 9, 513, 1000];
    for &nq in &sizes {
        for &nt in &sizes {
            for mode in 0..3 {
                let pool = tie_pool(&mut rng);
                let q = draw(nq, mode, &pool, &mut rng);
                let t = draw(nt, mode, &pool, &mut rng);
                let want = nearest_neighbours(&q, &t, MatchBackend::Portable).unwrap();
                let got = nearest_neighbours(&q, &t, MatchBackend::Avx2).unwrap();
                assert!(got == want, "{nq}x{nt} mode {mode}");
            }
        }
    }
}

#[test]
fn avx2_equals_portable_across_16_bit_chunks() {
    if !MatchBackend::Avx2.available() {
        return;
    }
    // The AVX2 kernel stores query and block indices in 16 bits and merges chunks of 2^16.
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for (nq, nt) in [(65_540, 9), (3, 65_540), (65_537, 33)] {
        for mode in [0, 2] {
            let pool = tie_pool(&mut rng);
            let q = draw(nq, mode, &pool, &mut rng);
            let t = draw(nt, mode, &pool, &mut rng);
            let want = nearest_neighbours(&q, &t, MatchBackend::Portable).unwrap();
            let got = nearest_neighbours(&q, &t, MatchBackend::Avx2).unwrap();
            assert!(got == want, "{nq}x{nt} mode {mode}");
        }
    }
}

mod prop {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]
        /// Random sizes across the 8-lane and 512-train tile boundaries; descriptors are indices
        /// into a 4-element pool of random descriptors (ties) or fully random words.
        #[test]
        fn avx2_equals_portable(
            pool in proptest::collection::vec(any::<[u64; 4]>(), 4),
            q in proptest::collection::vec((0..5usize, any::<[u64; 4]>()), 0..40),
            t in proptest::collection::vec((0..5usize, any::<[u64; 4]>()), 0..600),
        ) {
            prop_assume!(MatchBackend::Avx2.available());
            let pick = |v: &[(usize, Descriptor)]| -> Vec<Descriptor> {
                v.iter().map(|&(k, r)| if k < 4 { pool[k] } else { r }).collect()
            };
            let (q, t) = (pick(&q), pick(&t));
            prop_assert_eq!(
                nearest_neighbours(&q, &t, MatchBackend::Avx2).unwrap(),
                nearest_neighbours(&q, &t, MatchBackend::Portable).unwrap()
            );
        }
    }
}
