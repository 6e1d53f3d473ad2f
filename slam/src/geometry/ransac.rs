//! A generic RANSAC driver (thesis §3.4) with MSAC scoring, adaptive stopping and a final
//! least-squares refit on the inliers.
//!
//! Adaptive iteration count (thesis Eq 3.43–3.46): with inlier ratio w = 1 − e_outlier and
//! minimal sample size s, one sample is all-inlier with probability wˢ (Eq 3.43); after T samples
//! the probability that none was all-inlier is (1 − wˢ)ᵀ (Eq 3.44); requiring it to be below
//! 1 − p gives T = log(1 − p) / log(1 − wˢ) (Eq 3.45–3.46). T is recomputed from the best model's
//! inlier ratio after every improvement and capped at `max_iters`.
//!
//! Scoring is MSAC (Torr & Zisserman 2000): cost = Σ min(eᵢ², τ²), which ranks models like the
//! inlier count but also prefers tighter fits; partial sums allow an early bail-out as soon as a
//! model's cost exceeds the best one. Minimal solvers may return several models (5-point,
//! 7-point); degenerate samples (a solver returning nothing, or [`RansacProblem::is_degenerate`])
//! are skipped. All models of a sample are scored first; when the best of them is a new best
//! model, it (only) is locally optimized (LO-RANSAC, Chum et al. 2003: a
//! least-squares refit on up to 512 of its inliers, re-classified, up to 2 rounds), which makes the inlier ratio used by the
//! stopping rule close to the true one. After sampling, the best model is refit by least squares on its inliers and the
//! data re-classified, repeated while the cost decreases (at most twice).
//!
//! Sampling uses a `ChaCha8Rng` seeded from the configuration, so results are reproducible.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::SlamError;

/// A model-fitting problem RANSAC can solve.
pub trait RansacProblem {
    /// The estimated model.
    type Model: Clone;
    /// Size of a minimal sample.
    fn sample_size(&self) -> usize;
    /// Number of data points.
    fn num_data(&self) -> usize;
    /// True when a minimal sample is degenerate and must be skipped (default: never).
    fn is_degenerate(&self, _sample: &[usize]) -> bool {
        false
    }
    /// All models fitting a minimal sample (empty when the sample is degenerate).
    fn fit_minimal(&self, sample: &[usize]) -> Vec<Self::Model>;
    /// Least-squares fit on an inlier set (more than the minimal number of points).
    fn fit_refine(&self, inliers: &[usize]) -> Option<Self::Model>;
    /// Squared residual of datum `i` under `model` (same units as the threshold, squared).
    fn residual_sq(&self, model: &Self::Model, i: usize) -> f64;
    /// Inlier mask (eᵢ² ≤ τ²), returning the inlier count and the MSAC cost. Problems may
    /// override this with a tight loop.
    fn classify(&self, model: &Self::Model, thresh_sq: f64, mask: &mut [bool]) -> (usize, f64) {
        let (mut n, mut cost) = (0, 0.0);
        for (i, flag) in mask.iter_mut().enumerate() {
            let r = self.residual_sq(model, i);
            *flag = r <= thresh_sq;
            if *flag {
                n += 1;
                cost += r;
            } else {
                cost += thresh_sq;
            }
        }
        (n, cost)
    }
    /// True when the data are stored in a random order, so that any prefix is an unbiased
    /// sample (enables prefix-only classification in the local optimization; default: false).
    fn random_order(&self) -> bool {
        false
    }
    /// Appends to `out` the indices of the first inliers (in storage order) until `max` are
    /// found; returns the number of data scanned. Problems may override this with a tight loop.
    fn inlier_prefix(
        &self,
        model: &Self::Model,
        thresh_sq: f64,
        max: usize,
        out: &mut Vec<usize>,
    ) -> usize {
        for i in 0..self.num_data() {
            if self.residual_sq(model, i) <= thresh_sq {
                out.push(i);
                if out.len() >= max {
                    return i + 1;
                }
            }
        }
        self.num_data()
    }
    /// Maps a mask over the problem's internal data order to the caller's order (problems that
    /// store their data permuted override this; default: identity).
    fn to_caller_order(&self, mask: Vec<bool>) -> Vec<bool> {
        mask
    }
    /// MSAC cost Σ min(eᵢ², τ²), stopping early (returning `None`) once it exceeds `bail_out`.
    /// Problems may override this with a tight loop over flat arrays.
    fn cost(&self, model: &Self::Model, thresh_sq: f64, bail_out: f64) -> Option<f64> {
        let mut c = 0.0;
        for i in 0..self.num_data() {
            c += self.residual_sq(model, i).min(thresh_sq);
            if c > bail_out {
                return None;
            }
        }
        Some(c)
    }
}

/// RANSAC settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RansacConfig {
    /// Inlier threshold τ on the residual (not squared), in the problem's units.
    pub threshold: f64,
    /// Confidence p that an all-inlier sample was drawn (Eq 3.46), in (0, 1).
    pub confidence: f64,
    /// Maximum number of (non-degenerate) samples.
    pub max_iters: usize,
    /// Minimum number of inliers of an acceptable model.
    pub min_inliers: usize,
    /// Seed of the `ChaCha8Rng` sampler.
    pub seed: u64,
}

impl Default for RansacConfig {
    fn default() -> Self {
        RansacConfig {
            threshold: 1.0,
            confidence: 0.999,
            max_iters: 2000,
            min_inliers: 15,
            seed: 0,
        }
    }
}

/// The result of a RANSAC run.
#[derive(Debug, Clone, PartialEq)]
pub struct RansacResult<M> {
    /// The refit model.
    pub model: M,
    /// Inlier mask, one entry per datum.
    pub inliers: Vec<bool>,
    /// Number of inliers.
    pub n_inliers: usize,
    /// Number of minimal samples evaluated.
    pub iterations: usize,
}

/// Number of samples needed (Eq 3.46) for confidence `p` with inlier ratio `w` and sample size `s`.
pub fn required_iterations(w: f64, s: usize, p: f64, max_iters: usize) -> usize {
    let ws = w.clamp(0.0, 1.0).powi(s as i32);
    if ws >= 1.0 - 1e-15 {
        return 1;
    }
    if ws <= 0.0 {
        return max_iters;
    }
    let t = (1.0 - p).ln() / (1.0 - ws).ln();
    if t.is_finite() && t >= 0.0 {
        (t.ceil() as usize).clamp(1, max_iters)
    } else {
        max_iters
    }
}

/// Largest inlier subset used by the local optimization step.
const LO_MAX: usize = 512;
/// Maximum number of refit / re-classify rounds of the local optimization.
const LO_ROUNDS: usize = 2;
/// Maximum number of final refit (all inliers) / re-classify rounds.
const FINAL_ROUNDS: usize = 2;

/// Inliers of a model for the local optimization and the inlier ratio for the stopping rule:
/// when the data are stored in random order, only a prefix holding `LO_MAX` inliers is scanned
/// (an unbiased sample); otherwise all data are classified.
fn inlier_sample<P: RansacProblem>(p: &P, m: &P::Model, thresh_sq: f64) -> (Vec<usize>, f64) {
    let n = p.num_data();
    let mut idx = Vec::with_capacity(LO_MAX.min(n));
    if p.random_order() {
        let scanned = p.inlier_prefix(m, thresh_sq, LO_MAX, &mut idx);
        let ratio = idx.len() as f64 / scanned.max(1) as f64;
        (idx, ratio)
    } else {
        let (mask, n_in, _) = classify(p, m, thresh_sq);
        idx.extend((0..n).filter(|&i| mask[i]));
        (idx, n_in as f64 / n.max(1) as f64)
    }
}

fn classify<P: RansacProblem>(p: &P, m: &P::Model, thresh_sq: f64) -> (Vec<bool>, usize, f64) {
    let mut mask = vec![false; p.num_data()];
    let (n, cost) = p.classify(m, thresh_sq, &mut mask);
    (mask, n, cost)
}

/// Runs RANSAC on `problem`.
///
/// Errors: [`SlamError::InvalidParameter`] for a bad configuration, [`SlamError::TooFewPoints`]
/// when there are fewer data than a minimal sample, [`SlamError::NoConsensus`] when no model
/// reaches `min_inliers`.
pub fn ransac<P: RansacProblem>(
    problem: &P,
    cfg: &RansacConfig,
) -> Result<RansacResult<P::Model>, SlamError> {
    if !(cfg.threshold > 0.0 && cfg.threshold.is_finite()) {
        return Err(SlamError::InvalidParameter {
            name: "threshold",
            reason: format!("must be positive and finite, got {}", cfg.threshold),
        });
    }
    if !(cfg.confidence > 0.0 && cfg.confidence < 1.0) {
        return Err(SlamError::InvalidParameter {
            name: "confidence",
            reason: format!("must be in (0, 1), got {}", cfg.confidence),
        });
    }
    let (n, s) = (problem.num_data(), problem.sample_size());
    let needed = cfg.min_inliers.max(s);
    if n < s {
        return Err(SlamError::TooFewPoints { got: n, needed: s });
    }
    let thresh_sq = cfg.threshold * cfg.threshold;
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let max_iters = cfg.max_iters.max(1);
    let mut best: Option<(P::Model, f64)> = None;
    let mut best_cost = f64::INFINITY;
    let mut target = max_iters;
    let (mut iters, mut draws) = (0usize, 0usize);
    let mut sample = vec![0usize; s];
    while iters < target && draws < 20 * max_iters {
        draws += 1;
        for k in 0..s {
            loop {
                let c = rng.random_range(0..n);
                if !sample[..k].contains(&c) {
                    sample[k] = c;
                    break;
                }
            }
        }
        if problem.is_degenerate(&sample) {
            continue;
        }
        let models = problem.fit_minimal(&sample);
        if models.is_empty() {
            continue;
        }
        iters += 1;
        // Score every model of the sample (bail-out against the best so far, including the
        // sample's own best), then locally optimize only the sample's best one.
        let mut sample_best: Option<(P::Model, f64)> = None;
        for m in models {
            let bound = sample_best.as_ref().map_or(best_cost, |b| b.1);
            if let Some(c) = problem.cost(&m, thresh_sq, bound) {
                if c < bound {
                    sample_best = Some((m, c));
                }
            }
        }
        if let Some((m, c)) = sample_best {
            // Local optimization (LO-RANSAC): least-squares refit on a strided subset of at
            // most LO_MAX inliers; keep it when it lowers the cost.
            let (mut m, mut c) = (m, c);
            let (mut idx, mut ratio) = inlier_sample(problem, &m, thresh_sq);
            for _ in 0..LO_ROUNDS {
                if idx.len() <= 2 * s {
                    break;
                }
                let step = idx.len().div_ceil(LO_MAX);
                let sub: Vec<usize> = idx.iter().step_by(step).copied().collect();
                let Some(lo) = problem.fit_refine(&sub) else {
                    break;
                };
                match problem.cost(&lo, thresh_sq, c) {
                    Some(c_lo) if c_lo < c => {
                        (m, c) = (lo, c_lo);
                        (idx, ratio) = inlier_sample(problem, &m, thresh_sq);
                    }
                    _ => break,
                }
            }
            best_cost = c;
            target = target.min(required_iterations(ratio, s, cfg.confidence, max_iters));
            best = Some((m, c));
        }
    }
    let Some((mut model, _)) = best else {
        return Err(SlamError::NoConsensus { inliers: 0, needed });
    };
    let (mut mask, mut n_in, mut cost) = classify(problem, &model, thresh_sq);
    for _ in 0..FINAL_ROUNDS {
        if n_in <= s {
            break;
        }
        let idx: Vec<usize> = (0..n).filter(|&i| mask[i]).collect();
        let Some(refit) = problem.fit_refine(&idx) else {
            break;
        };
        let (m2, n2, c2) = classify(problem, &refit, thresh_sq);
        if c2 < cost {
            (model, mask, n_in, cost) = (refit, m2, n2, c2);
        } else {
            break;
        }
    }
    if n_in < needed {
        return Err(SlamError::NoConsensus {
            inliers: n_in,
            needed,
        });
    }
    Ok(RansacResult {
        model,
        inliers: problem.to_caller_order(mask),
        n_inliers: n_in,
        iterations: iters,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Line y = a x + b through 2-point samples.
    struct Line(Vec<(f64, f64)>);
    impl RansacProblem for Line {
        type Model = (f64, f64);
        fn sample_size(&self) -> usize {
            2
        }
        fn num_data(&self) -> usize {
            self.0.len()
        }
        fn fit_minimal(&self, s: &[usize]) -> Vec<(f64, f64)> {
            let ((x0, y0), (x1, y1)) = (self.0[s[0]], self.0[s[1]]);
            if (x1 - x0).abs() < 1e-12 {
                return vec![];
            }
            let a = (y1 - y0) / (x1 - x0);
            vec![(a, y0 - a * x0)]
        }
        fn fit_refine(&self, idx: &[usize]) -> Option<(f64, f64)> {
            let n = idx.len() as f64;
            let (mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0);
            for &i in idx {
                let (x, y) = self.0[i];
                (sx, sy, sxx, sxy) = (sx + x, sy + y, sxx + x * x, sxy + x * y);
            }
            let a = (n * sxy - sx * sy) / (n * sxx - sx * sx);
            Some((a, (sy - a * sx) / n))
        }
        fn residual_sq(&self, m: &(f64, f64), i: usize) -> f64 {
            let (x, y) = self.0[i];
            (y - m.0 * x - m.1).powi(2)
        }
    }

    #[test]
    fn eq_3_46_iteration_count() {
        // 50 % outliers, s = 8, p = 0.99: log(0.01)/log(1 − 0.5⁸) = 1177.
        assert_eq!(required_iterations(0.5, 8, 0.99, 100_000), 1177);
        assert_eq!(required_iterations(1.0, 8, 0.99, 100), 1);
        assert_eq!(required_iterations(0.0, 8, 0.99, 100), 100);
    }

    #[test]
    fn line_with_outliers_is_recovered_deterministically() {
        let mut pts = Vec::new();
        for i in 0..100 {
            let x = i as f64 * 0.1;
            pts.push((x, 2.0 * x + 1.0));
        }
        for i in 0..40 {
            pts.push((i as f64 * 0.25, 50.0 + ((i * 37) % 11) as f64));
        }
        let cfg = RansacConfig {
            threshold: 1e-6,
            ..Default::default()
        };
        let r = ransac(&Line(pts.clone()), &cfg).unwrap();
        assert!((r.model.0 - 2.0).abs() < 1e-9 && (r.model.1 - 1.0).abs() < 1e-9);
        assert_eq!(r.n_inliers, 100);
        assert!(r.inliers[..100].iter().all(|&b| b) && r.inliers[100..].iter().all(|&b| !b));
        assert_eq!(r, ransac(&Line(pts), &cfg).unwrap());
    }
}
