//! Gate 3 of the runner issue: the propagated dead-reckoning covariance (thesis Eq 5.4–5.6) means
//! what it claims. Over 60 Monte-Carlo runs of the simulated thesis square (physics, PID and noisy
//! encoders; no rendering), the average NEES of the odometry pose at several times must lie inside
//! the two-sided 95 % χ² interval for 3·N degrees of freedom.

use std::path::Path;

use nalgebra::Vector3;
use slam::vo::{between, fusion::wrap, Frame, Vslam, VslamConfig, WheelReading};
use twin::runner::{slam_config, true_calibration};
use twin::source::Twin;

/// Two-sided 95 % bounds of χ²(k)/k by the Wilson–Hilferty approximation (accurate to < 1 % here).
fn chi2_mean_bounds(k: f64) -> (f64, f64) {
    let z = 1.959964;
    let a = 2.0 / (9.0 * k);
    let q = |z: f64| (1.0 - a + z * a.sqrt()).powi(3);
    (q(-z), q(z))
}

#[test]
fn odometry_nees_is_inside_the_95_percent_chi2_bounds() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/thesis_square.ron");
    let base = sim::scenario::Scenario::from_path(&path).expect("scenario");
    let runs = 60u64;
    let checkpoints = [150usize, 300, 450];
    let mut nees_sum = vec![0.0; checkpoints.len() + 1];
    let mut counted = vec![0usize; checkpoints.len() + 1];
    for seed in 0..runs {
        let mut s = base.clone();
        s.seed = 1000 + seed;
        let cfg: VslamConfig = VslamConfig {
            fuse: false,
            ..slam_config(&s).expect("cfg")
        };
        let mut slam = Vslam::new(cfg, true_calibration(&s)).expect("slam");
        let mut twin = Twin::new(s, false).expect("twin");
        let mut truth0: Option<Vector3<f64>> = None;
        let mut last = None;
        let mut i = 0usize;
        while let Some(f) = twin.next_frame().expect("frame") {
            let t = Vector3::new(f.tick.truth.x_m, f.tick.truth.y_m, f.tick.truth.theta_rad);
            let t0 = *truth0.get_or_insert(t);
            let wheels: Vec<WheelReading> = f
                .tick
                .encoders
                .iter()
                .map(|e| WheelReading::new(e.dt_s, e.left_rpm, e.right_rpm))
                .collect();
            let r = slam.process(&Frame {
                t_s: f.tick.t_s,
                image: None,
                wheels: &wheels,
                right: None,
            });
            let truth = between(&t0, &t);
            let mut e = r.odometry - truth;
            e.z = wrap(e.z);
            let nees = |e: &Vector3<f64>| {
                r.odometry_cov
                    .try_inverse()
                    .map(|pi| (e.transpose() * pi * e)[0])
            };
            if let Some(k) = checkpoints.iter().position(|&c| c == i) {
                if let Some(v) = nees(&e) {
                    nees_sum[k] += v;
                    counted[k] += 1;
                }
            }
            last = nees(&e);
            i += 1;
        }
        if let Some(v) = last {
            nees_sum[checkpoints.len()] += v;
            counted[checkpoints.len()] += 1;
        }
    }
    let (lo, hi) = chi2_mean_bounds(3.0 * runs as f64);
    for (k, (&s, &n)) in nees_sum.iter().zip(&counted).enumerate() {
        assert_eq!(n as u64, runs, "checkpoint {k} reached in every run");
        let mean = s / n as f64 / 3.0;
        let at = checkpoints
            .get(k)
            .map(|c| format!("frame {c}"))
            .unwrap_or_else(|| "final".into());
        println!("NEES/3 at {at}: {mean:.3} (95 % bounds {lo:.3} … {hi:.3})");
        assert!(
            mean > lo && mean < hi,
            "NEES/3 {mean} at {at} outside [{lo}, {hi}]"
        );
    }
}
