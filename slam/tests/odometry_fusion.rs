//! Encoder + VO-rotation EKF fusion ([`HeadingFusion`]) on synthetic data: the thesis square
//! driven twice, noisy encoders (σ = 1.144 RPM per wheel and 0.1 s window), VO relative
//! rotations every 1 s (σ = 0.005 rad, 5 % gross outliers). Fusion must reduce the heading error
//! of dead reckoning, reject the outliers and stay consistent.

use nalgebra::{Matrix3, SVector, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use slam::filter::numerical_jacobian;
use slam::odometry::{DeadReckoning, DiffDriveModel, RobotGeometry, WheelReading};
use slam::se2::{wrap_angle, Se2};
use slam::vo::fusion::HeadingFusion;
use slam::SlamError;
use std::f64::consts::FRAC_PI_2;

const SIGMA_RPM: f64 = 1.144;

/// The pose of a state vector, heading wrapped.
fn pose(v: &Vector3<f64>) -> Se2 {
    Se2::new(v.x, v.y, v.z)
}
const SIGMA_VO: f64 = 0.005;
const DT: f64 = 0.1;
/// Shortest keyframe-to-current baseline for a direction update (m).
const MIN_BASELINE_M: f64 = 0.02;

/// The filter at the origin with zero covariance; `gate_probability = None`: no gate.
fn filter(gate_probability: Option<f64>) -> HeadingFusion {
    match gate_probability {
        Some(p) => {
            HeadingFusion::with_gate_probability(Vector3::zeros(), Matrix3::zeros(), p).unwrap()
        }
        None => HeadingFusion::new(Vector3::zeros(), Matrix3::zeros(), f64::INFINITY),
    }
}

fn square(g: &RobotGeometry, laps: usize) -> Vec<WheelReading> {
    let v = 20.0 * g.metres_per_rpm_second();
    let omega = 2.0 * v / g.track_m;
    let mut out = Vec::new();
    let mut seg = |dur: f64, l: f64, r: f64| {
        let n = (dur / DT).floor() as usize;
        for _ in 0..n {
            out.push(WheelReading::new(DT, l, r));
        }
        let rest = dur - n as f64 * DT;
        if rest > 1e-9 {
            out.push(WheelReading::new(rest, l, r));
        }
    };
    for _ in 0..4 * laps {
        seg(1.0 / v, 20.0, 20.0);
        seg(FRAC_PI_2 / omega, -20.0, 20.0);
    }
    out
}

/// The encoder reading of a true window: each wheel speed plus N(0, σ²) RPM (left first).
fn measured(truth: &WheelReading, rng: &mut ChaCha8Rng) -> WheelReading {
    let enc = Normal::new(0.0, SIGMA_RPM).unwrap();
    WheelReading::new(
        truth.dt_s,
        truth.left_rpm + enc.sample(rng),
        truth.right_rpm + enc.sample(rng),
    )
}

struct RunStats {
    dr_heading_sq: f64,
    fu_heading_sq: f64,
    dr_pos_sq: f64,
    fu_pos_sq: f64,
    fu_nees_theta: f64,
    injected: usize,
    rejected_outliers: usize,
    rejected_inliers: usize,
}

fn run(seed: u64, gate_probability: Option<f64>, use_direction: bool) -> RunStats {
    let g = RobotGeometry::default();
    let truth_r = square(&g, 2);
    let m = DiffDriveModel::new(g, 0.0).unwrap();
    let noisy = DiffDriveModel::new(g, SIGMA_RPM).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let vo = Normal::new(0.0, SIGMA_VO).unwrap();
    let mut dr = DeadReckoning::new(g, SIGMA_RPM, Se2::default()).unwrap();
    let mut fu = filter(gate_probability);
    let mut truth = Vector3::zeros();
    let mut truth_kf = truth;
    let (mut injected, mut rej_out, mut rej_in) = (0, 0, 0);
    for (i, rd) in truth_r.iter().enumerate() {
        truth = DiffDriveModel::apply(&truth, &m.increment(rd));
        let meas = measured(rd, &mut rng);
        dr.update(&meas).unwrap();
        fu.predict_reading(&noisy, &meas).unwrap();
        if (i + 1) % 10 == 0 {
            let outlier = rng.random::<f64>() < 0.05;
            let err = if outlier {
                0.2 + 0.3 * rng.random::<f64>()
            } else {
                vo.sample(&mut rng)
            };
            let z = wrap_angle(truth[2] - truth_kf[2] + err);
            let out = fu.update_heading_change(z, SIGMA_VO * SIGMA_VO);
            injected += outlier as usize;
            if !out.accepted {
                if outlier {
                    rej_out += 1;
                } else {
                    rej_in += 1;
                }
            }
            if use_direction {
                let d = truth - truth_kf;
                if d.fixed_rows::<2>(0).norm() > 0.05 {
                    let bearing = wrap_angle(d[1].atan2(d[0]) - truth_kf[2] + vo.sample(&mut rng));
                    match fu.update_direction(bearing, SIGMA_VO * SIGMA_VO, MIN_BASELINE_M) {
                        Ok(_) | Err(SlamError::Degenerate(_)) => {}
                        Err(e) => panic!("{e}"),
                    }
                }
            }
            fu.reset_clone();
            truth_kf = truth;
        }
    }
    let t = pose(&truth);
    let ed = dr.pose().error_to(&t);
    let ef = pose(&fu.pose()).error_to(&t);
    RunStats {
        dr_heading_sq: ed[2] * ed[2],
        fu_heading_sq: ef[2] * ef[2],
        dr_pos_sq: ed.fixed_rows::<2>(0).norm_squared(),
        fu_pos_sq: ef.fixed_rows::<2>(0).norm_squared(),
        fu_nees_theta: ef[2] * ef[2] / fu.cov()[(2, 2)],
        injected,
        rejected_outliers: rej_out,
        rejected_inliers: rej_in,
    }
}

fn monte_carlo(
    runs: usize,
    gate: Option<f64>,
    dir: bool,
) -> (f64, f64, f64, f64, f64, usize, usize, usize) {
    let mut acc = (0.0, 0.0, 0.0, 0.0, 0.0, 0, 0, 0);
    for k in 0..runs {
        let s = run(1000 + k as u64, gate, dir);
        acc.0 += s.dr_heading_sq;
        acc.1 += s.fu_heading_sq;
        acc.2 += s.dr_pos_sq;
        acc.3 += s.fu_pos_sq;
        acc.4 += s.fu_nees_theta;
        acc.5 += s.injected;
        acc.6 += s.rejected_outliers;
        acc.7 += s.rejected_inliers;
    }
    let n = runs as f64;
    (
        (acc.0 / n).sqrt(),
        (acc.1 / n).sqrt(),
        (acc.2 / n).sqrt(),
        (acc.3 / n).sqrt(),
        acc.4 / n,
        acc.5,
        acc.6,
        acc.7,
    )
}

#[test]
fn fusion_reduces_heading_error_and_gates_outliers() {
    let runs = 60;
    let (dr_h, fu_h, dr_p, fu_p, nees_t, inj, rej_o, rej_i) = monte_carlo(runs, Some(0.99), false);
    println!(
        "final heading RMSE over {runs} runs: dead reckoning {:.3} deg, fusion {:.3} deg; \
         position RMSE DR {dr_p:.4} m, fusion {fu_p:.4} m; heading NEES {nees_t:.3}; \
         outliers injected {inj}, rejected {rej_o}; inliers rejected {rej_i}",
        dr_h.to_degrees(),
        fu_h.to_degrees()
    );
    assert!(fu_h < 0.5 * dr_h, "fusion {fu_h} vs DR {dr_h}");
    assert!(fu_p < dr_p);
    assert!(rej_o as f64 >= 0.95 * inj as f64, "{rej_o} of {inj}");
    // 1 % gate → about 1 % of inliers rejected (≈ 55 updates per run).
    assert!((rej_i as f64) < 0.03 * 55.0 * runs as f64);
    // Heading NEES (1 DOF) over the runs: consistent (χ²_60 95 % bounds ≈ [0.69, 1.39]).
    let (lo, hi) = slam::filter::mean_nees_bounds(1, runs, 0.95).unwrap();
    assert!(
        nees_t > lo && nees_t < hi,
        "heading NEES {nees_t} not in [{lo}, {hi}]"
    );
    // Without gating the outliers corrupt the heading.
    let (_, fu_h_nogate, ..) = monte_carlo(runs, None, false);
    println!(
        "fusion heading RMSE without gate: {:.3} deg",
        fu_h_nogate.to_degrees()
    );
    assert!(fu_h_nogate > 2.0 * fu_h);
}

#[test]
fn direction_updates_reduce_position_error() {
    let runs = 30;
    let (_, fu_h, dr_p, fu_p_rot, ..) = monte_carlo(runs, Some(0.99), false);
    let (_, fu_h_dir, _, fu_p_dir, ..) = monte_carlo(runs, Some(0.99), true);
    println!(
        "position RMSE: DR {dr_p:.4} m, rotation-only {fu_p_rot:.4} m, rotation+direction {fu_p_dir:.4} m; \
         heading {:.3} / {:.3} deg",
        fu_h.to_degrees(),
        fu_h_dir.to_degrees()
    );
    assert!(fu_p_dir < fu_p_rot);
}

#[test]
fn measurement_jacobians_match_finite_differences() {
    let s = SVector::<f64, 6>::from_row_slice(&[1.2, 0.4, 0.3, 0.2, -0.1, -0.2]);
    let (_, heading_jac) = HeadingFusion::heading_change_model(&s);
    let (_, direction_jac) = HeadingFusion::direction_model(&s).unwrap();
    type Model = fn(&SVector<f64, 6>) -> f64;
    let models: [(Model, SVector<f64, 6>); 2] = [
        (|x| HeadingFusion::heading_change_model(x).0, heading_jac),
        (
            |x| HeadingFusion::direction_model(x).unwrap().0,
            direction_jac,
        ),
    ];
    for (k, (h, jac)) in models.iter().enumerate() {
        let num = numerical_jacobian(|x: &SVector<f64, 6>| SVector::<f64, 1>::new(h(x)), &s, 1e-6);
        let err = (num - jac.transpose()).abs().max();
        assert!(err < 1e-9, "model {k}: {err}");
    }
    // The bearing has no derivative where the clone and the current position coincide.
    let same = SVector::<f64, 6>::from_row_slice(&[0.2, -0.1, 0.3, 0.2, -0.1, -0.2]);
    assert!(HeadingFusion::direction_model(&same).is_none());
}

#[test]
fn exact_measurements_keep_the_truth_and_bad_input_errors() {
    // Exact encoders and exact VO: the filter stays on the truth to machine precision.
    let g = RobotGeometry::default();
    let m = DiffDriveModel::new(g, 0.0).unwrap();
    let noisy = DiffDriveModel::new(g, SIGMA_RPM).unwrap();
    let r = SIGMA_VO * SIGMA_VO;
    let mut fu = filter(Some(0.99));
    let mut truth = Vector3::zeros();
    let mut kf = truth;
    for (i, rd) in square(&g, 1).iter().enumerate() {
        truth = DiffDriveModel::apply(&truth, &m.increment(rd));
        fu.predict_reading(&noisy, rd).unwrap();
        if (i + 1) % 10 == 0 {
            let out = fu.update_heading_change(wrap_angle(truth[2] - kf[2]), r);
            assert!(out.accepted && out.innovation_rad.abs() < 1e-12);
            fu.reset_clone();
            kf = truth;
        }
    }
    let e = pose(&fu.pose()).error_to(&pose(&truth));
    assert!(e.abs().max() < 1e-12, "{e}");
    assert!((fu.gate_chi2() - 6.634896601).abs() < 1e-6);
    // Bad input: flagged or a typed error, the state unchanged.
    let (pose, cov) = (fu.pose(), *fu.full_covariance());
    assert!(!fu.update_heading_change(f64::NAN, r).accepted);
    assert!(!fu.update_heading_change(0.0, f64::NAN).accepted);
    assert!(fu
        .predict_reading(&noisy, &WheelReading::new(0.0, 1.0, 1.0))
        .is_err());
    assert!(fu
        .predict_reading(&noisy, &WheelReading::new(0.1, f64::NAN, 1.0))
        .is_err());
    assert!(fu.update_direction(0.0, 0.0, MIN_BASELINE_M).is_err());
    assert!(fu.update_direction(0.0, r, -1.0).is_err());
    fu.reset_clone();
    assert_eq!(fu.keyframe_pose(), fu.pose());
    assert!(matches!(
        fu.update_direction(0.0, r, MIN_BASELINE_M),
        Err(SlamError::Degenerate(_))
    ));
    assert_eq!(fu.pose(), pose);
    assert_eq!(fu.cov(), cov.fixed_view::<3, 3>(0, 0).into_owned());
    assert!(HeadingFusion::with_gate_probability(pose, Matrix3::zeros(), 1.5).is_err());
}

#[test]
fn naive_absolute_heading_update_is_overconfident_cloning_is_not() {
    // Naive alternative: update θ with z = θ_k,fused + Δθ_vo and R = σ² (ignoring that θ_k,fused
    // is uncertain and correlated with θ). Its heading NEES explodes; the cloned filter's does not.
    use nalgebra::{Matrix1, RowVector3, Vector1};
    use slam::filter::ExtendedKalmanFilter;
    let g = RobotGeometry::default();
    let truth_r = square(&g, 2);
    let m = DiffDriveModel::new(g, SIGMA_RPM).unwrap();
    let m0 = DiffDriveModel::new(g, 0.0).unwrap();
    let runs = 60;
    let (mut nees_naive, mut nees_clone) = (0.0, 0.0);
    for k in 0..runs {
        let mut rng = ChaCha8Rng::seed_from_u64(500 + k);
        let vo = Normal::new(0.0, SIGMA_VO).unwrap();
        let mut fu = filter(None);
        let mut naive =
            ExtendedKalmanFilter::<3>::new(nalgebra::Vector3::zeros(), Matrix3::zeros()).unwrap();
        let mut truth = Vector3::zeros();
        let mut truth_kf = truth;
        let mut naive_kf_theta = 0.0;
        for (i, rd) in truth_r.iter().enumerate() {
            truth = DiffDriveModel::apply(&truth, &m0.increment(rd));
            let meas = measured(rd, &mut rng);
            fu.predict_reading(&m, &meas).unwrap();
            let inc = m.increment(&meas);
            let s = *naive.state();
            let ji = DiffDriveModel::jacobian_input(&s);
            let q = ji * m.body_noise(&meas) * ji.transpose();
            naive
                .predict(
                    |x| DiffDriveModel::apply(x, &inc),
                    |x| DiffDriveModel::jacobian_state(x, &inc),
                    &q,
                )
                .unwrap();
            if (i + 1) % 10 == 0 {
                let dz = wrap_angle(truth[2] - truth_kf[2] + vo.sample(&mut rng));
                fu.update_heading_change(dz, SIGMA_VO * SIGMA_VO);
                fu.reset_clone();
                let z = Vector1::new(wrap_angle(naive_kf_theta + dz));
                naive
                    .update_with_residual(
                        &z,
                        |x| Vector1::new(x[2]),
                        |_| RowVector3::new(0.0, 0.0, 1.0),
                        &Matrix1::new(SIGMA_VO * SIGMA_VO),
                        None,
                        |a, b| Vector1::new(wrap_angle(a[0] - b[0])),
                    )
                    .unwrap();
                naive_kf_theta = naive.state()[2];
                truth_kf = truth;
            }
        }
        let en = wrap_angle(naive.state()[2] - truth[2]);
        nees_naive += en * en / naive.covariance()[(2, 2)];
        let ec = wrap_angle(fu.pose()[2] - truth[2]);
        nees_clone += ec * ec / fu.cov()[(2, 2)];
    }
    let (nees_naive, nees_clone) = (nees_naive / runs as f64, nees_clone / runs as f64);
    let (lo, hi) = slam::filter::mean_nees_bounds(1, runs as usize, 0.95).unwrap();
    println!("heading NEES (1 DOF, {runs} runs, bounds [{lo:.3}, {hi:.3}]): cloning {nees_clone:.3}, naive absolute update {nees_naive:.3}");
    assert!(nees_clone > lo && nees_clone < hi);
    assert!(nees_naive > 5.0 * hi);
}
