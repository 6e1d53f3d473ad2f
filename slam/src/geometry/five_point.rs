//! The calibrated 5-point relative pose solver (Nistér 2004) and its RANSAC estimation.
//!
//! Five matches in normalized coordinates give 5 rows of the epipolar system (Eq 4.89–4.91);
//! its 4-D nullspace parametrizes E = x E₁ + y E₂ + z E₃ + E₄. The essential-matrix constraints
//! det E = 0 and 2 E Eᵀ E − tr(E Eᵀ) E = 0 give 10 cubic equations in (x, y, z)
//! (`constraints`). They are solved by Nistér's hidden-variable method (`nister`): a 10×10
//! elimination, a 3×3 polynomial matrix B(z) whose determinant is a degree-10 polynomial, its
//! real roots by Sturm sequences (`sturm`) and (x, y) from the nullspace of B(z). When that
//! elimination is singular, the Gröbner basis / action-matrix method of Stewénius, Engels &
//! Nistér 2006 (`groebner`, eigenvalues of a 10×10 matrix, about twice slower) is used
//! instead; it is also the reference the polynomial solver is tested against. [`five_point()`]
//! polishes every root by Gauss–Newton on the 10 cubics; inside RANSAC the roots are used as
//! found.
//!
//! RANSAC residual: the Sampson distance in normalized coordinates (threshold = pixels / focal);
//! refit on inliers (`refit`): normalized 8-point on the inliers (smallest eigenvector by
//! inverse iteration) followed by the singular-value correction.

mod constraints;
mod groebner;
mod nister;
mod refit;
mod sturm;

use nalgebra::{Matrix3, Vector2};

use super::epipolar::{EpipolarProblem, EpipolarSolver};
use super::essential::correct_essential;
use super::linalg::{mat3_from_row_major, nullspace9};
use super::ransac::{ransac, RansacConfig, RansacResult};
use super::sampson::epipolar_row;
use crate::error::SlamError;

/// All essential matrices (unit Frobenius norm) consistent with 5 normalized matches.
pub fn five_point(x1n: &[Vector2<f64>], x2n: &[Vector2<f64>]) -> Vec<Matrix3<f64>> {
    if x1n.len() != 5 || x2n.len() != 5 {
        return Vec::new();
    }
    let rows: Vec<[f64; 9]> = (0..5)
        .map(|i| epipolar_row(x1n[i].x, x1n[i].y, x2n[i].x, x2n[i].y))
        .collect();
    solve_rows(&rows, 3)
}

/// The solutions for 5 epipolar rows: nullspace, constraints, Nistér's solver (action-matrix
/// fallback); `polish_steps` Gauss–Newton steps per root.
fn solve_rows(rows: &[[f64; 9]], polish_steps: usize) -> Vec<Matrix3<f64>> {
    let Some(basis) = nullspace9(rows, 4) else {
        return Vec::new();
    };
    let c = constraints::constraints(&basis);
    if !c.iter().all(|v| v.is_finite()) {
        return Vec::new();
    }
    nister::solve_nister(&basis, &c, polish_steps)
        .unwrap_or_else(|| groebner::solve_groebner(&basis, &c, polish_steps))
}

/// The 5-point minimal solver for E (least-squares refit: normalized 8-point on the inliers
/// followed by the singular-value correction).
#[derive(Debug, Clone, Copy, Default)]
pub struct FivePoint;

impl EpipolarSolver for FivePoint {
    const SAMPLE_SIZE: usize = 5;
    fn check(x1n: &[Vector2<f64>], x2n: &[Vector2<f64>]) -> Result<(), SlamError> {
        if x1n.len() != x2n.len() {
            return Err(SlamError::InvalidParameter {
                name: "x1n/x2n",
                reason: "lengths differ".into(),
            });
        }
        if x1n.len() < 5 {
            return Err(SlamError::TooFewPoints {
                got: x1n.len(),
                needed: 5,
            });
        }
        Ok(())
    }
    fn fit_minimal(p: &EssentialProblem, s: &[usize]) -> Vec<Matrix3<f64>> {
        let rows: Vec<[f64; 9]> = s
            .iter()
            .map(|&i| {
                let (a, b, c, d) = p.m.get(i);
                epipolar_row(a, b, c, d)
            })
            .collect();
        solve_rows(&rows, 0)
    }
    fn fit_refine(p: &EssentialProblem, idx: &[usize]) -> Option<Matrix3<f64>> {
        let e = mat3_from_row_major(&refit::smallest_eigvec_fast(&p.normal_matrix(idx))?);
        correct_essential(&(p.t2t * e * p.t1))
    }
}

/// RANSAC problem for E with the 5-point minimal solver on normalized (undistorted, K removed)
/// matches (stored once, scrambled).
pub type EssentialProblem = EpipolarProblem<FivePoint>;

/// RANSAC essential matrix (5-point) on normalized matches; `cfg.threshold` is the Sampson
/// distance in normalized units (pixels / focal length).
pub fn ransac_essential(
    x1n: &[Vector2<f64>],
    x2n: &[Vector2<f64>],
    cfg: &RansacConfig,
) -> Result<RansacResult<Matrix3<f64>>, SlamError> {
    ransac(&EssentialProblem::new(x1n, x2n)?, cfg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Vector3};
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Five exact normalized matches of random points seen by two cameras, and E = [t]× R.
    fn sample(rng: &mut ChaCha8Rng) -> (Vec<[f64; 9]>, Matrix3<f64>) {
        let r = *Rotation3::new(Vector3::from_fn(|_, _| rng.random_range(-0.3..0.3))).matrix();
        let t = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
        let rows = (0..5)
            .map(|_| {
                let p1 = Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(2.0..6.0),
                );
                let p2 = r * p1 + t;
                epipolar_row(p1.x / p1.z, p1.y / p1.z, p2.x / p2.z, p2.y / p2.z)
            })
            .collect();
        let e = super::super::linalg::skew(&t) * r;
        (rows, e / e.norm())
    }

    fn dist(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
        (a - b).norm().min((a + b).norm())
    }

    /// Both minimal solvers on the same five rows: (Nistér, Gröbner), or `None` when Nistér's
    /// elimination falls back.
    #[allow(clippy::type_complexity)]
    fn both(rows: &[[f64; 9]]) -> Option<(Vec<Matrix3<f64>>, Vec<Matrix3<f64>>)> {
        let basis = nullspace9(rows, 4).unwrap();
        let c = constraints::constraints(&basis);
        let g = groebner::solve_groebner(&basis, &c, 0);
        nister::solve_nister(&basis, &c, 0).map(|n| (n, g))
    }

    #[test]
    fn nister_and_groebner_find_the_same_solutions() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (mut err_n, mut err_g, mut pair) = (vec![], vec![], vec![]);
        let (mut fallbacks, mut count_differs, mut total) = (0, 0, 0);
        let best = |s: &[Matrix3<f64>], e: &Matrix3<f64>| {
            s.iter().map(|m| dist(m, e)).fold(f64::INFINITY, f64::min)
        };
        for _ in 0..500 {
            let (rows, e_true) = sample(&mut rng);
            let Some((n, g)) = both(&rows) else {
                fallbacks += 1;
                continue;
            };
            total += n.len();
            count_differs += (n.len() != g.len()) as usize;
            err_n.push(best(&n, &e_true));
            err_g.push(best(&g, &e_true));
            pair.extend(n.iter().map(|m| best(&g, m)));
        }
        let q = |v: &mut Vec<f64>, f: f64| {
            v.sort_by(f64::total_cmp);
            v[((v.len() - 1) as f64 * f) as usize]
        };
        let (n50, n100) = (q(&mut err_n, 0.5), q(&mut err_n, 1.0));
        let (g50, g100) = (q(&mut err_g, 0.5), q(&mut err_g, 1.0));
        let (p50, p99) = (q(&mut pair, 0.5), q(&mut pair, 0.99));
        println!(
            "unpolished 5-point, 500 exact samples: Nistér {fallbacks} fallbacks, {:.2} real \
             solutions, count differs from Gröbner in {count_differs}; |E − E_true| median / worst: \
             Nistér {n50:.1e} / {n100:.1e}, Gröbner {g50:.1e} / {g100:.1e}; Nistér to nearest \
             Gröbner solution median {p50:.1e}, 99 % {p99:.1e}",
            total as f64 / (500 - fallbacks) as f64
        );
        assert!(fallbacks <= 5 && count_differs <= 10);
        assert!(n50 < 1e-12 && n100 < 1e-6 && g100 < 1e-6);
        assert!(p50 < 1e-12 && p99 < 1e-6);
    }

    #[test]
    fn nister_matches_groebner_on_random_samples() {
        // Unrelated random matches (RANSAC's outlier samples): roots of any size, |z| ≫ 1 included.
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        let (mut pair, mut count_differs, mut fallbacks, mut total) = (vec![], 0, 0, 0);
        for _ in 0..500 {
            let rows: Vec<[f64; 9]> = (0..5)
                .map(|_| {
                    let v: [f64; 4] = std::array::from_fn(|_| rng.random_range(-0.5..0.5));
                    epipolar_row(v[0], v[1], v[2], v[3])
                })
                .collect();
            let Some((n, g)) = both(&rows) else {
                fallbacks += 1;
                continue;
            };
            total += g.len();
            count_differs += (n.len() != g.len()) as usize;
            pair.extend(
                n.iter()
                    .map(|m| g.iter().map(|q| dist(m, q)).fold(f64::INFINITY, f64::min)),
            );
        }
        pair.sort_by(f64::total_cmp);
        let q = |f: f64| pair[((pair.len() - 1) as f64 * f) as usize];
        println!(
            "random samples: {fallbacks} fallbacks, {:.2} real solutions, count differs in \
             {count_differs}; Nistér to nearest Gröbner solution median {:.1e}, 99 % {:.1e}",
            total as f64 / 500.0,
            q(0.5),
            q(0.99)
        );
        assert!(fallbacks == 0 && count_differs <= 10);
        assert!(q(0.5) < 1e-12 && q(0.99) < 1e-6);
    }

    #[test]
    fn polished_solutions_are_exact() {
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        let mut worst = 0.0_f64;
        for _ in 0..200 {
            let (rows, e_true) = sample(&mut rng);
            let sols = solve_rows(&rows, 3);
            let best = sols
                .iter()
                .map(|m| dist(m, &e_true))
                .fold(f64::INFINITY, f64::min);
            worst = worst.max(best);
        }
        println!("5-point polished: worst |E − E_true| {worst:.2e}");
        assert!(worst < 1e-12, "worst {worst:e}");
    }

    #[test]
    fn bad_input_gives_no_solution() {
        let p = Vector2::new(0.1, 0.2);
        assert!(five_point(&[p; 4], &[p; 4]).is_empty());
        assert!(five_point(&[p; 5], &[p; 5]).is_empty());
        let mut q = [Vector2::new(0.3, -0.1); 5];
        q[2].x = f64::NAN;
        let r: Vec<Vector2<f64>> = (0..5).map(|i| Vector2::new(0.1 * i as f64, 0.05)).collect();
        assert!(five_point(&q, &r).is_empty());
    }
}
