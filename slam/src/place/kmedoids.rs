//! k-medoids clustering of binary descriptors under the Hamming distance (thesis §3.5.2).
//!
//! What is implemented:
//! * **Seeding — k-medoids++**: the first medoid is uniform; every further medoid is drawn with
//!   probability proportional to D(x)², D being the Hamming distance to the nearest medoid
//!   chosen so far (as k-means++). If every point already coincides with a medoid, the next one
//!   is uniform among the unchosen points.
//! * **Alternating phase** (the fast "Voronoi iteration" variant of PAM, as described in §3.5.2):
//!   assign every point to its nearest medoid (ties → lowest cluster index), then replace each
//!   cluster's medoid by the member minimizing the summed distance to the cluster's members;
//!   repeat until no medoid changes or `max_iter` updates have been made. A candidate replaces
//!   the current medoid only if strictly better, so the total cost never increases and the
//!   iteration terminates.
//! * **Medoid sample cap**: the exact medoid of an m-point cluster costs O(m²). When
//!   m > `medoid_sample_cap`, the candidates are the current medoid plus `medoid_sample_cap − 1`
//!   members drawn without replacement; each candidate's cost is still summed exactly over the
//!   whole cluster (O(cap·m), with early exit once it exceeds the best). The update is then
//!   approximate, but still never increases the cost. Clusters with m ≤ cap are exact.
//! * **Optional swap phase (FastPAM1, Schubert & Rousseeuw 2019)**: after the alternating phase,
//!   candidate non-medoids x are tried as a replacement of every medoid at once in O(n + k)
//!   using nearest / second-nearest distances (the exact PAM cost change, summed over all n
//!   points); the best improving swap for x is applied eagerly (as in FasterPAM) and the nearest
//!   tables are refreshed. The candidates of a pass are all non-medoids when there are at most
//!   `swap_candidate_cap` of them, otherwise `swap_candidate_cap` drawn without replacement
//!   (a CLARANS-like sampled pass, O(cap·n)); `swap_candidate_cap = 0` disables the phase. At
//!   most `max_swap_passes` passes; if any swap was applied, the alternating phase is run
//!   again. This repairs the typical local minimum of the alternating phase (two medoids in one
//!   natural cluster, another cluster without any).
//! * **Restarts**: the whole procedure is repeated `restarts` times from fresh seedings drawn
//!   from one `ChaCha8Rng` seeded with `seed`; the run of lowest total cost is returned (the
//!   thesis re-ran the clustering to escape local minima).
//!
//! Cost = Σ over points of the Hamming distance to their assigned medoid.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::PlaceError;
use crate::{hamming, Descriptor};

/// Parameters of [`kmedoids`].
#[derive(Debug, Clone, PartialEq)]
pub struct KMedoidsConfig {
    /// Number of clusters (1 ≤ k ≤ number of points).
    pub k: usize,
    /// Maximum number of medoid updates per restart (shared by the alternating phases before
    /// and after the swap phase).
    pub max_iter: usize,
    /// Number of independent seedings; the lowest-cost result is kept (≥ 1).
    pub restarts: usize,
    /// Maximum number of medoid candidates evaluated per cluster and update (≥ 1); clusters no
    /// larger than this are updated exactly.
    pub medoid_sample_cap: usize,
    /// Number of swap candidates per FastPAM1 pass (all non-medoids if fewer; 0 disables).
    pub swap_candidate_cap: usize,
    /// Maximum number of swap passes.
    pub max_swap_passes: usize,
    /// Seed of the `ChaCha8Rng` driving seeding and candidate sampling.
    pub seed: u64,
}

impl KMedoidsConfig {
    /// Defaults for `k` clusters: 50 iterations, 3 restarts, medoid sample cap 256, swap phase
    /// with 2 passes of up to 256 candidates (a pass costs ≤ 256·n distances), seed 0.
    pub fn new(k: usize) -> Self {
        Self {
            k,
            max_iter: 50,
            restarts: 3,
            medoid_sample_cap: 256,
            swap_candidate_cap: 256,
            max_swap_passes: 2,
            seed: 0,
        }
    }
}

/// Output of [`kmedoids`] (the best restart).
#[derive(Debug, Clone, PartialEq)]
pub struct KMedoidsResult {
    /// Indices into the input of the k medoids (distinct).
    pub medoids: Vec<usize>,
    /// For every input point, the index (0..k) of its cluster (its nearest medoid).
    pub assignment: Vec<usize>,
    /// Total cost: Σ Hamming distance of each point to its medoid.
    pub cost: u64,
    /// Cost after the initial assignment and after every later assignment / swap pass of the
    /// returned restart; non-increasing, last element equals `cost`.
    pub cost_history: Vec<u64>,
    /// Number of medoid updates performed in the alternating phase.
    pub iterations: usize,
    /// Whether the alternating phase stopped because no medoid changed.
    pub converged: bool,
}

/// Partition `data` into `cfg.k` clusters around medoids (see the module docs for the method).
///
/// Errors: [`PlaceError::EmptyInput`] for no data, [`PlaceError::TooFewPoints`] for k > n,
/// [`PlaceError::InvalidConfig`] for k = 0, restarts = 0 or medoid_sample_cap = 0.
pub fn kmedoids(data: &[Descriptor], cfg: &KMedoidsConfig) -> Result<KMedoidsResult, PlaceError> {
    if data.is_empty() {
        return Err(PlaceError::EmptyInput);
    }
    if cfg.k == 0 {
        return Err(PlaceError::InvalidConfig("k must be at least 1"));
    }
    if cfg.k > data.len() {
        return Err(PlaceError::TooFewPoints {
            k: cfg.k,
            n: data.len(),
        });
    }
    if cfg.restarts == 0 {
        return Err(PlaceError::InvalidConfig("restarts must be at least 1"));
    }
    if cfg.medoid_sample_cap == 0 {
        return Err(PlaceError::InvalidConfig(
            "medoid_sample_cap must be at least 1",
        ));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let mut best: Option<KMedoidsResult> = None;
    for _ in 0..cfg.restarts {
        let run = run_once(data, cfg, &mut rng);
        if best.as_ref().is_none_or(|b| run.cost < b.cost) {
            best = Some(run);
        }
    }
    best.ok_or(PlaceError::InvalidConfig("restarts must be at least 1"))
}

fn run_once(data: &[Descriptor], cfg: &KMedoidsConfig, rng: &mut ChaCha8Rng) -> KMedoidsResult {
    let mut medoids = seed_plus_plus(data, cfg.k, rng);
    let (mut assignment, mut cost) = assign(data, &medoids);
    let mut cost_history = vec![cost];
    let mut iterations = 0;
    let mut converged = false;
    alternate(
        data,
        cfg,
        rng,
        &mut medoids,
        &mut assignment,
        &mut cost,
        &mut cost_history,
        &mut iterations,
        &mut converged,
    );
    if cfg.k >= 2 && cfg.k < data.len() && cfg.swap_candidate_cap > 0 {
        let mut swapped = false;
        for _ in 0..cfg.max_swap_passes {
            if !swap_pass(data, &mut medoids, cfg.swap_candidate_cap, rng) {
                break;
            }
            swapped = true;
            (assignment, cost) = assign(data, &medoids);
            cost_history.push(cost);
        }
        if swapped {
            converged = false;
            alternate(
                data,
                cfg,
                rng,
                &mut medoids,
                &mut assignment,
                &mut cost,
                &mut cost_history,
                &mut iterations,
                &mut converged,
            );
        }
    }
    KMedoidsResult {
        medoids,
        assignment,
        cost,
        cost_history,
        iterations,
        converged,
    }
}

/// Alternating phase: medoid update + reassignment until no medoid changes or the (shared)
/// iteration budget is spent.
#[allow(clippy::too_many_arguments)]
fn alternate(
    data: &[Descriptor],
    cfg: &KMedoidsConfig,
    rng: &mut ChaCha8Rng,
    medoids: &mut [usize],
    assignment: &mut Vec<usize>,
    cost: &mut u64,
    cost_history: &mut Vec<u64>,
    iterations: &mut usize,
    converged: &mut bool,
) {
    while *iterations < cfg.max_iter {
        *iterations += 1;
        if !update_medoids(data, medoids, assignment, cfg.medoid_sample_cap, rng) {
            *converged = true;
            return;
        }
        (*assignment, *cost) = assign(data, medoids);
        cost_history.push(*cost);
    }
}

/// k-medoids++ seeding with probability ∝ squared distance to the nearest chosen medoid.
fn seed_plus_plus(data: &[Descriptor], k: usize, rng: &mut ChaCha8Rng) -> Vec<usize> {
    let n = data.len();
    let mut chosen = vec![false; n];
    let first = rng.random_range(0..n);
    chosen[first] = true;
    let mut medoids = vec![first];
    let mut dist: Vec<u32> = data.iter().map(|x| hamming(x, &data[first])).collect();
    while medoids.len() < k {
        let total: u64 = dist.iter().map(|&d| u64::from(d) * u64::from(d)).sum();
        let next = if total == 0 {
            // Every point coincides with a medoid: uniform among the unchosen indices.
            let mut r = rng.random_range(0..n - medoids.len());
            let mut pick = 0;
            for (i, &c) in chosen.iter().enumerate() {
                if !c {
                    if r == 0 {
                        pick = i;
                        break;
                    }
                    r -= 1;
                }
            }
            pick
        } else {
            let mut r = rng.random_range(0..total);
            let mut pick = 0;
            for (i, &d) in dist.iter().enumerate() {
                let d = u64::from(d) * u64::from(d);
                if r < d {
                    pick = i;
                    break;
                }
                r -= d;
            }
            pick
        };
        chosen[next] = true;
        medoids.push(next);
        for (d, x) in dist.iter_mut().zip(data) {
            *d = (*d).min(hamming(x, &data[next]));
        }
    }
    medoids
}

/// Nearest-medoid assignment (ties → lowest cluster index) and its total cost.
pub(crate) fn assign(data: &[Descriptor], medoids: &[usize]) -> (Vec<usize>, u64) {
    let centres: Vec<Descriptor> = medoids.iter().map(|&m| data[m]).collect();
    let mut cost = 0u64;
    let assignment = data
        .iter()
        .map(|x| {
            let (j, d) = nearest(x, &centres);
            cost += u64::from(d);
            j
        })
        .collect();
    (assignment, cost)
}

/// Index of the nearest centre (ties → lowest index) and its distance. `centres` is non-empty.
#[inline]
pub(crate) fn nearest(x: &Descriptor, centres: &[Descriptor]) -> (usize, u32) {
    let mut best = (0, u32::MAX);
    for (j, c) in centres.iter().enumerate() {
        let d = hamming(x, c);
        if d < best.1 {
            best = (j, d);
        }
    }
    best
}

/// Replace each medoid by the best (sampled) member of its cluster; returns whether any changed.
fn update_medoids(
    data: &[Descriptor],
    medoids: &mut [usize],
    assignment: &[usize],
    cap: usize,
    rng: &mut ChaCha8Rng,
) -> bool {
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); medoids.len()];
    for (i, &j) in assignment.iter().enumerate() {
        members[j].push(i);
    }
    let mut changed = false;
    for (medoid, cluster) in medoids.iter_mut().zip(&members) {
        if cluster.is_empty() {
            continue;
        }
        let current = *medoid;
        let mut best_cost: u64 = cluster
            .iter()
            .map(|&i| u64::from(hamming(&data[i], &data[current])))
            .sum();
        let mut best = current;
        let candidates: Vec<usize> = if cluster.len() <= cap {
            cluster.clone()
        } else {
            // Partial Fisher–Yates: cap − 1 distinct random members (the current medoid is
            // already the incumbent).
            let mut pool = cluster.clone();
            let take = cap - 1;
            for t in 0..take {
                let s = rng.random_range(t..pool.len());
                pool.swap(t, s);
            }
            pool.truncate(take);
            pool
        };
        for c in candidates {
            if c == current {
                continue;
            }
            let centre = data[c];
            let mut sum = 0u64;
            for &i in cluster {
                sum += u64::from(hamming(&data[i], &centre));
                if sum >= best_cost {
                    break;
                }
            }
            if sum < best_cost {
                best_cost = sum;
                best = c;
            }
        }
        if best != current {
            *medoid = best;
            changed = true;
        }
    }
    changed
}

/// Nearest medoid slot, its distance and the second-nearest distance of one point.
#[derive(Clone, Copy)]
struct NearEntry {
    near: u32,
    second: u32,
    d_near: u32,
    d_second: u32,
}

fn nearest_entry(x: &Descriptor, centres: &[Descriptor]) -> NearEntry {
    let mut e = NearEntry {
        near: 0,
        second: 0,
        d_near: u32::MAX,
        d_second: u32::MAX,
    };
    for (j, c) in centres.iter().enumerate() {
        let d = hamming(x, c);
        if d < e.d_near {
            (e.second, e.d_second) = (e.near, e.d_near);
            (e.near, e.d_near) = (j as u32, d);
        } else if d < e.d_second {
            (e.second, e.d_second) = (j as u32, d);
        }
    }
    e
}

fn nearest_tables(data: &[Descriptor], centres: &[Descriptor], t: &mut Vec<NearEntry>) {
    t.clear();
    t.extend(data.iter().map(|x| nearest_entry(x, centres)));
}

/// Refresh the tables after medoid slot `j` became `centres[j]`: points whose nearest or second
/// nearest was `j` are recomputed (O(k)); the others only compare with the new medoid. Ties
/// resolve to the lowest slot, as in a full recomputation.
fn update_tables(data: &[Descriptor], centres: &[Descriptor], j: usize, t: &mut [NearEntry]) {
    let ju = j as u32;
    for (x, e) in data.iter().zip(t.iter_mut()) {
        if e.near == ju || e.second == ju {
            *e = nearest_entry(x, centres);
            continue;
        }
        let d = hamming(x, &centres[j]);
        if d < e.d_near || (d == e.d_near && ju < e.near) {
            (e.second, e.d_second) = (e.near, e.d_near);
            (e.near, e.d_near) = (ju, d);
        } else if d < e.d_second || (d == e.d_second && ju < e.second) {
            (e.second, e.d_second) = (ju, d);
        }
    }
}

/// Removal loss of every medoid: Σ over its points of (second-nearest − nearest distance).
fn removal_loss(t: &[NearEntry], loss: &mut [i64]) {
    loss.fill(0);
    for e in t {
        loss[e.near as usize] += i64::from(e.d_second) - i64::from(e.d_near);
    }
}

/// One FastPAM1 pass with eager swaps over all or `cap` sampled non-medoid candidates; returns
/// whether any swap was applied. Requires 2 ≤ k < n.
fn swap_pass(data: &[Descriptor], medoids: &mut [usize], cap: usize, rng: &mut ChaCha8Rng) -> bool {
    let k = medoids.len();
    let mut is_medoid = vec![false; data.len()];
    for &m in medoids.iter() {
        is_medoid[m] = true;
    }
    let mut candidates: Vec<usize> = (0..data.len()).filter(|&i| !is_medoid[i]).collect();
    if candidates.len() > cap {
        for t in 0..cap {
            let s = rng.random_range(t..candidates.len());
            candidates.swap(t, s);
        }
        candidates.truncate(cap);
        candidates.sort_unstable();
    }
    let mut centres: Vec<Descriptor> = medoids.iter().map(|&m| data[m]).collect();
    let mut t = Vec::with_capacity(data.len());
    nearest_tables(data, &centres, &mut t);
    let mut loss = vec![0i64; k];
    removal_loss(&t, &mut loss);
    let mut improved = false;
    let mut delta = vec![0i64; k];
    for x in candidates {
        let cand = data[x];
        delta.copy_from_slice(&loss);
        let mut shared = 0i64;
        for (y, e) in data.iter().zip(&t) {
            let d = hamming(y, &cand);
            if d < e.d_near {
                shared += i64::from(d) - i64::from(e.d_near);
                delta[e.near as usize] += i64::from(e.d_near) - i64::from(e.d_second);
            } else if d < e.d_second {
                delta[e.near as usize] += i64::from(d) - i64::from(e.d_second);
            }
        }
        let (j, best) = delta
            .iter()
            .enumerate()
            .map(|(j, &dl)| (j, dl + shared))
            .fold((0, i64::MAX), |a, b| if b.1 < a.1 { b } else { a });
        if best < 0 {
            medoids[j] = x;
            centres[j] = cand;
            update_tables(data, &centres, j, &mut t);
            removal_loss(&t, &mut loss);
            improved = true;
        }
    }
    improved
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn incremental_table_update_matches_full_recomputation() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        // Few distinct values so that ties are frequent.
        let data: Vec<Descriptor> = (0..300)
            .map(|_| [rng.random_range(0..16u64), 0, 0, 0])
            .collect();
        let mut centres: Vec<Descriptor> = data[..6].to_vec();
        let mut t = Vec::new();
        nearest_tables(&data, &centres, &mut t);
        for _ in 0..200 {
            let j = rng.random_range(0..centres.len());
            centres[j] = data[rng.random_range(0..data.len())];
            update_tables(&data, &centres, j, &mut t);
            let mut full = Vec::new();
            nearest_tables(&data, &centres, &mut full);
            for ((a, b), x) in t.iter().zip(&full).zip(&data) {
                assert_eq!((a.d_near, a.d_second), (b.d_near, b.d_second));
                assert_eq!(a.near, b.near);
                assert_ne!(a.near, a.second);
                assert_eq!(hamming(x, &centres[a.second as usize]), a.d_second);
            }
        }
    }
}
