//! Covariances that mean what they claim, on the twin. For N independent runs of a consistent
//! estimator with a 3-DOF error, the sum of the N NEES values at a given time is χ²(3N); the mean
//! NEES must lie in the two-sided 95 % band of χ²(3N)/N (`slam::filter::mean_nees_bounds`, exact
//! quantiles, the one helper every NEES test uses).
//!
//! - Dead reckoning (gate 3 of the runner issue, thesis Eq 5.4–5.6): 60 Monte-Carlo runs of the
//!   simulated thesis square (physics, PID and noisy encoders; no rendering).
//! - The fused EKF (encoders + visual heading, [`slam::vo::fusion`]): rendered runs of the thesis
//!   square's first side and corner over many seeds.

use std::path::Path;

use nalgebra::Vector3;
use slam::filter::mean_nees_bounds;
use slam::se2::{between, wrap_angle};
use slam::vo::{Frame, Vslam, VslamConfig, WheelReading};
use twin::bridge::{slam_config, true_calibration};
use twin::runner::report::truth_in_start_frame;
use twin::runner::run_vslam_shared;
use twin::source::Twin;

#[test]
fn odometry_nees_is_inside_the_95_percent_chi2_bounds() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/thesis_square.ron");
    let base = sim::spec::scenario::Scenario::from_path(&path).expect("scenario");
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
            e.z = wrap_angle(e.z);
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
    let (lo, hi) = mean_nees_bounds(3, runs as usize, 0.95).expect("band");
    for (k, (&s, &n)) in nees_sum.iter().zip(&counted).enumerate() {
        assert_eq!(n as u64, runs, "checkpoint {k} reached in every run");
        let mean = s / n as f64;
        let at = checkpoints
            .get(k)
            .map(|c| format!("frame {c}"))
            .unwrap_or_else(|| "final".into());
        println!("odometry mean NEES at {at}: {mean:.3} (95 % band {lo:.3} … {hi:.3})");
        assert!(
            mean > lo && mean < hi,
            "mean NEES {mean} at {at} outside [{lo}, {hi}]"
        );
    }
}

/// The fused estimator's pose error against its own reported covariance (`FrameResult::cov`,
/// the runner's `estimate_cov`), over 60 seeds of the thesis square's first side and corner
/// (1 m straight, 90° turn, rendered): the mean NEES at the end of the side, in the corner and
/// at the end inside the 95 % band for 60 × 3 DOF ([2.41, 3.65]). Measured 2.91, 2.86, 2.85: the
/// lateral component is conservative (e²/σ² 0.50–0.68), x and θ slightly optimistic (1.05–1.28).
#[test]
fn fused_ekf_nees_is_inside_the_95_percent_chi2_bounds() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/thesis_square.ron");
    let mut base = sim::spec::scenario::Scenario::from_path(&path).expect("scenario");
    base.motion = vec![
        sim::spec::motion::MotionStep::Straight {
            metres: 1.0,
            rpm: 20.0,
        },
        sim::spec::motion::MotionStep::Turn {
            degrees: 90.0,
            rpm: 20.0,
        },
    ];
    let runs = 60usize;
    let mut comp = [Vector3::<f64>::zeros(); 3];
    let mut sums: Vec<f64> = Vec::new();
    let mut names: Vec<String> = Vec::new();
    for seed in 0..runs as u64 {
        let mut s = base.clone();
        s.seed = 2000 + seed;
        let cfg = slam_config(&s).expect("config");
        assert!(cfg.fuse, "the thesis square fuses encoders and vision");
        let cal = true_calibration(&s);
        let rec = run_vslam_shared(s, &[(cal, cfg)], false)
            .expect("run")
            .remove(0);
        let truth = truth_in_start_frame(&rec.truth);
        let n = truth.len();
        // End of the side (the robot stops driving), the middle of the turn, the end.
        let side_end = rec
            .truth_v_omega
            .iter()
            .rposition(|&(v, _)| v.abs() > 0.02)
            .expect("drives");
        let turn_mid = side_end + (n - 1 - side_end) / 2;
        let at = [
            ("end of side", side_end),
            ("mid turn", turn_mid),
            ("final", n - 1),
        ];
        if sums.is_empty() {
            sums = vec![0.0; at.len()];
            names = at.iter().map(|(a, i)| format!("{a} (frame {i})")).collect();
        }
        for (k, &(_, i)) in at.iter().enumerate() {
            let mut e = rec.estimate[i] - truth[i];
            e.z = wrap_angle(e.z);
            let info = rec.estimate_cov[i]
                .try_inverse()
                .expect("covariance invertible");
            sums[k] += (e.transpose() * info * e)[0];
            comp[k] += e
                .component_mul(&e)
                .component_div(&rec.estimate_cov[i].diagonal());
        }
    }
    let (lo, hi) = mean_nees_bounds(3, runs, 0.95).expect("band");
    for (k, (name, s)) in names.iter().zip(&sums).enumerate() {
        let mean = s / runs as f64;
        println!(
            "  per component e²/σ²: {:?}",
            (comp[k] / runs as f64).as_slice()
        );
        println!("fused mean NEES at {name}: {mean:.3} (95 % band {lo:.3} … {hi:.3})");
        assert!(
            mean > lo && mean < hi,
            "fused mean NEES {mean} at {name} outside [{lo}, {hi}]"
        );
    }
}
