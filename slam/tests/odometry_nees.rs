//! Consistency of encoder dead reckoning (issue gate 3): Monte-Carlo NEES along the thesis
//! square (4 × (1 m straight at 20 RPM, 90° turn in place), 0.1 s windows, measured RPM = true +
//! N(0, 1.144)). The average NEES over N runs of a consistent 3-DOF estimator lies within the
//! two-sided 95 % bounds `χ²_{3N}(0.025)/N … χ²_{3N}(0.975)/N` (exact χ² quantiles from
//! `slam::filter::chi2`, cross-checked against Wilson–Hilferty).

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use slam::filter::{chi2_quantile_wilson_hilferty, mean_nees_bounds};
use slam::odometry::{DeadReckoning, DiffDriveModel, RobotGeometry, WheelReading};
use slam::se2::Se2;
use std::f64::consts::FRAC_PI_2;

const SIGMA_RPM: f64 = 1.144;
const RUNS: usize = 100;
const DT: f64 = 0.1;

/// Windows for a segment of `duration_s` at constant wheel speeds: full 0.1 s windows plus the
/// remainder as a shorter window.
fn segment(duration_s: f64, left_rpm: f64, right_rpm: f64, out: &mut Vec<WheelReading>) {
    let full = (duration_s / DT).floor() as usize;
    for _ in 0..full {
        out.push(WheelReading::new(DT, left_rpm, right_rpm));
    }
    let rest = duration_s - full as f64 * DT;
    if rest > 1e-9 {
        out.push(WheelReading::new(rest, left_rpm, right_rpm));
    }
}

/// True readings of the thesis square and the indices (reading counts) after each segment.
fn thesis_square(g: &RobotGeometry) -> (Vec<WheelReading>, Vec<usize>) {
    let k = g.metres_per_rpm_second();
    let v = 20.0 * k; // m/s
    let omega = 2.0 * v / g.track_m; // rad/s, wheels at ∓20 RPM
    let mut r = Vec::new();
    let mut marks = Vec::new();
    for _ in 0..4 {
        segment(1.0 / v, 20.0, 20.0, &mut r);
        marks.push(r.len());
        segment(FRAC_PI_2 / omega, -20.0, 20.0, &mut r);
        marks.push(r.len());
    }
    (r, marks)
}

/// Average NEES at each mark over `RUNS` runs, with the filter assuming `assumed_sigma`.
fn monte_carlo(assumed_sigma: f64, seed: u64) -> (Vec<f64>, Vec<usize>, Se2) {
    let g = RobotGeometry::default();
    let (truth_r, marks) = thesis_square(&g);
    // Ground truth: the exact arc update of the true readings (exact for constant speeds).
    let m = DiffDriveModel::new(g, 0.0).unwrap();
    let mut truth = Vec::with_capacity(truth_r.len() + 1);
    let mut s = Vector3::zeros();
    truth.push(s);
    for rd in &truth_r {
        s = DiffDriveModel::apply(&s, &m.increment(rd));
        truth.push(s);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, SIGMA_RPM).unwrap();
    let mut sums = vec![0.0; marks.len()];
    for _ in 0..RUNS {
        let mut dr = DeadReckoning::new(g, assumed_sigma, Se2::default()).unwrap();
        let mut mi = 0;
        for (i, rd) in truth_r.iter().enumerate() {
            let meas = WheelReading::new(
                rd.dt_s,
                rd.left_rpm + noise.sample(&mut rng),
                rd.right_rpm + noise.sample(&mut rng),
            );
            let (pose, cov) = dr.update(&meas).unwrap();
            if mi < marks.len() && i + 1 == marks[mi] {
                let e = pose.error_to(&Se2::new(truth[i + 1].x, truth[i + 1].y, truth[i + 1].z));
                let chol = cov.cholesky().expect("covariance positive definite");
                sums[mi] += e.dot(&chol.solve(&e));
                mi += 1;
            }
        }
    }
    let end = truth.last().unwrap();
    let end = Se2::new(end.x, end.y, end.z);
    (sums.iter().map(|s| s / RUNS as f64).collect(), marks, end)
}

#[test]
fn dead_reckoning_nees_within_95_percent_chi2_bounds() {
    let (nees, marks, end) = monte_carlo(SIGMA_RPM, 20261213);
    // The square closes on itself (exact ground truth).
    assert!(end.x.abs() < 1e-9 && end.y.abs() < 1e-9 && end.theta.abs() < 1e-9);
    let (lo, hi) = mean_nees_bounds(3, RUNS, 0.95).unwrap();
    let wh_lo = chi2_quantile_wilson_hilferty(0.025, 3 * RUNS).unwrap() / RUNS as f64;
    let wh_hi = chi2_quantile_wilson_hilferty(0.975, 3 * RUNS).unwrap() / RUNS as f64;
    assert!((lo - wh_lo).abs() < 1e-3 && (hi - wh_hi).abs() < 1e-3);
    println!("95% bounds of mean NEES (3 DOF x {RUNS} runs): [{lo:.4}, {hi:.4}] (Wilson-Hilferty [{wh_lo:.4}, {wh_hi:.4}])");
    for (k, (v, m)) in nees.iter().zip(&marks).enumerate() {
        let what = if k % 2 == 0 {
            "after straight"
        } else {
            "after turn"
        };
        println!(
            "segment {} {what} (reading {m}): mean NEES = {v:.4}",
            k / 2 + 1
        );
    }
    // Checked poses: end of first straight, after first turn, half way, and the final pose.
    for k in [0, 1, 3, 5, 7] {
        assert!(
            nees[k] > lo && nees[k] < hi,
            "mark {k}: NEES {} outside [{lo}, {hi}]",
            nees[k]
        );
    }
}

#[test]
fn underestimated_noise_fails_the_nees_test() {
    // The same test must fail when the filter assumes half the true σ (NEES ≈ 4 × 3).
    let (nees, _, _) = monte_carlo(SIGMA_RPM / 2.0, 7);
    let (_, hi) = mean_nees_bounds(3, RUNS, 0.95).unwrap();
    println!("assumed sigma/2: final mean NEES = {:.3}", nees[7]);
    assert!(nees[7] > hi);
    assert!((nees[7] / 12.0 - 1.0).abs() < 0.3);
}
