//! k-medoids (thesis §3.5.2) on synthetic binary descriptors.

mod common;

use common::{flip, random_desc};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use slam::place::{kmedoids, KMedoidsConfig, KMedoidsResult, PlaceError};
use slam::{hamming, Descriptor};

/// `k` random centres, `m` members each within ≤ `radius` bits; returns (data, true labels).
fn clusters(k: usize, m: usize, radius: usize, seed: u64) -> (Vec<Descriptor>, Vec<usize>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let centres: Vec<Descriptor> = (0..k).map(|_| random_desc(&mut rng)).collect();
    let mut items: Vec<(Descriptor, usize)> = Vec::new();
    for (c, centre) in centres.iter().enumerate() {
        for _ in 0..m {
            let r = rng.random_range(0..=radius);
            items.push((flip(centre, r, &mut rng), c));
        }
    }
    // Shuffle so clusters are interleaved.
    for i in (1..items.len()).rev() {
        let j = rng.random_range(0..=i);
        items.swap(i, j);
    }
    items.into_iter().unzip()
}

fn same_partition(a: &[usize], b: &[usize]) -> bool {
    a.len() == b.len()
        && (0..a.len()).all(|i| (0..a.len()).all(|j| (a[i] == a[j]) == (b[i] == b[j])))
}

fn check_invariants(data: &[Descriptor], r: &KMedoidsResult, k: usize) {
    assert_eq!(r.medoids.len(), k);
    let mut sorted = r.medoids.clone();
    sorted.sort_unstable();
    sorted.dedup();
    assert_eq!(sorted.len(), k, "medoids must be distinct points");
    let mut cost = 0u64;
    for (i, x) in data.iter().enumerate() {
        let d_assigned = hamming(x, &data[r.medoids[r.assignment[i]]]);
        let d_best = r
            .medoids
            .iter()
            .map(|&m| hamming(x, &data[m]))
            .min()
            .unwrap();
        assert_eq!(
            d_assigned, d_best,
            "point {i} not assigned to its nearest medoid"
        );
        cost += u64::from(d_assigned);
    }
    assert_eq!(cost, r.cost);
    assert_eq!(*r.cost_history.last().unwrap(), r.cost);
    for w in r.cost_history.windows(2) {
        assert!(w[1] <= w[0], "cost increased: {:?}", r.cost_history);
    }
}

#[test]
fn recovers_well_separated_clusters_exactly() {
    for seed in 0..5 {
        let (data, truth) = clusters(8, 30, 4, 100 + seed);
        for (cap, swap) in [(256, 3000), (8, 0), (256, 0)] {
            let cfg = KMedoidsConfig {
                medoid_sample_cap: cap,
                swap_candidate_cap: swap,
                seed,
                ..KMedoidsConfig::new(8)
            };
            let r = kmedoids(&data, &cfg).unwrap();
            check_invariants(&data, &r, 8);
            assert!(
                same_partition(&truth, &r.assignment),
                "seed {seed} cap {cap}: partition not recovered"
            );
            // Each medoid lies within the cluster radius of its centre → ≤ 8 bits to members.
            for (i, x) in data.iter().enumerate() {
                assert!(hamming(x, &data[r.medoids[r.assignment[i]]]) <= 8);
            }
        }
    }
}

#[test]
fn cost_never_increases_and_invariants_hold() {
    // Loose clusters (members up to 60 bits from their centre) so medoids do move; on purely
    // random descriptors the seeded medoids are already Voronoi medoids.
    let (data, _) = clusters(10, 60, 60, 7);
    let mut exact_checked = 0;
    for (cap, swap, restarts) in [(16, 0, 1), (600, 0, 2), (32, 1000, 3)] {
        let cfg = KMedoidsConfig {
            medoid_sample_cap: cap,
            swap_candidate_cap: swap,
            restarts,
            seed: 3,
            ..KMedoidsConfig::new(10)
        };
        let r = kmedoids(&data, &cfg).unwrap();
        check_invariants(&data, &r, 10);
        assert!(r.cost_history.len() >= 2, "expected some improvement");
        if r.converged && cap >= data.len() {
            exact_checked += 1;
            // Exact update at convergence: every medoid minimizes its cluster's summed distance.
            for (j, &m) in r.medoids.iter().enumerate() {
                let members: Vec<usize> =
                    (0..data.len()).filter(|&i| r.assignment[i] == j).collect();
                let sum = |c: usize| -> u64 {
                    members
                        .iter()
                        .map(|&i| u64::from(hamming(&data[i], &data[c])))
                        .sum()
                };
                let best = members.iter().map(|&c| sum(c)).min().unwrap();
                assert_eq!(sum(m), best, "medoid {j} is not the exact cluster medoid");
            }
        }
        assert!(r.cost_history.last() < r.cost_history.first());
    }
    assert_eq!(exact_checked, 1, "the exact-medoid check must run once");
}

#[test]
fn swap_phase_never_worse_than_alternating_alone() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let data: Vec<Descriptor> = (0..400).map(|_| random_desc(&mut rng)).collect();
    for seed in 0..4 {
        let base = KMedoidsConfig {
            swap_candidate_cap: 0,
            restarts: 1,
            seed,
            ..KMedoidsConfig::new(6)
        };
        let with_swap = KMedoidsConfig {
            swap_candidate_cap: 1000,
            ..base.clone()
        };
        let a = kmedoids(&data, &base).unwrap();
        let b = kmedoids(&data, &with_swap).unwrap();
        check_invariants(&data, &b, 6);
        assert!(b.cost <= a.cost, "swap {} > alternating {}", b.cost, a.cost);
        // Same seeding and alternating phase: the swap history extends the alternating one.
        assert_eq!(&b.cost_history[..a.cost_history.len()], &a.cost_history[..]);
    }
}

/// Exhaustive optimum over all k-subsets of medoids.
fn brute_force_cost(data: &[Descriptor], k: usize) -> u64 {
    fn rec(data: &[Descriptor], k: usize, start: usize, chosen: &mut Vec<usize>, best: &mut u64) {
        if chosen.len() == k {
            let c: u64 = data
                .iter()
                .map(|x| {
                    chosen
                        .iter()
                        .map(|&m| u64::from(hamming(x, &data[m])))
                        .min()
                        .unwrap()
                })
                .sum();
            *best = (*best).min(c);
            return;
        }
        for i in start..data.len() {
            chosen.push(i);
            rec(data, k, i + 1, chosen, best);
            chosen.pop();
        }
    }
    let mut best = u64::MAX;
    rec(data, k, 0, &mut Vec::new(), &mut best);
    best
}

#[test]
fn pam_with_swaps_reaches_exhaustive_optimum_on_small_sets() {
    for seed in 0..6 {
        // Loosely clustered: 4 centres, radius 40 bits, so the optimum is not trivial.
        let (data, _) = clusters(4, 4, 40, 500 + seed);
        let opt = brute_force_cost(&data, 4);
        let r = kmedoids(&data, &KMedoidsConfig::new(4)).unwrap();
        check_invariants(&data, &r, 4);
        assert_eq!(r.cost, opt, "seed {seed}");
    }
}

#[test]
fn deterministic_for_a_seed() {
    let (data, _) = clusters(5, 40, 20, 9);
    let cfg = KMedoidsConfig {
        medoid_sample_cap: 10,
        seed: 42,
        ..KMedoidsConfig::new(5)
    };
    let a = kmedoids(&data, &cfg).unwrap();
    let b = kmedoids(&data, &cfg).unwrap();
    assert_eq!(a, b);
}

#[test]
fn edge_cases_and_typed_errors() {
    let (data, _) = clusters(2, 3, 2, 1);
    let err = kmedoids(&data, &KMedoidsConfig::new(7)).unwrap_err();
    assert!(
        matches!(err, PlaceError::TooFewPoints { k: 7, n: 6 }),
        "{err:?}"
    );
    let err = kmedoids(&[], &KMedoidsConfig::new(2)).unwrap_err();
    assert!(matches!(err, PlaceError::EmptyInput), "{err:?}");
    let err = kmedoids(&data, &KMedoidsConfig::new(0)).unwrap_err();
    assert!(matches!(err, PlaceError::InvalidConfig(_)), "{err:?}");
    let cfg = KMedoidsConfig {
        restarts: 0,
        ..KMedoidsConfig::new(2)
    };
    assert!(matches!(
        kmedoids(&data, &cfg),
        Err(PlaceError::InvalidConfig(_))
    ));
    // k = n: every point is its own medoid, cost 0.
    let r = kmedoids(&data, &KMedoidsConfig::new(6)).unwrap();
    assert_eq!(r.cost, 0);
    check_invariants(&data, &r, 6);
    // Duplicated points: fewer distinct values than k still yields k distinct medoid indices.
    let dup = vec![data[0]; 5];
    let r = kmedoids(&dup, &KMedoidsConfig::new(3)).unwrap();
    assert_eq!(r.cost, 0);
    check_invariants(&dup, &r, 3);
}
