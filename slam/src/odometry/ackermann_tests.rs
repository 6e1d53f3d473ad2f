use super::*;
use crate::filter::{mean_nees_bounds, numerical_jacobian};
use nalgebra::SVector;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

fn model(w: f64) -> AckermannModel {
    let g = RobotGeometry {
        wheel_radius_m: 0.04,
        track_m: 0.2,
    };
    AckermannModel::new(g, 0.25, 1.144, 0.1, w).expect("model")
}

fn reading(l: f64, r: f64, steer_deg: f64) -> AckermannReading {
    AckermannReading {
        wheels: WheelReading::new(0.1, l, r),
        steer_deg,
    }
}

#[test]
fn input_and_state_jacobians_match_finite_differences() {
    for w in [0.0, 0.7, 1.0] {
        let m = model(w);
        for (l, r, d) in [
            (20.0f64, 21.5f64, 12.0f64),
            (18.0, 18.0, 0.0),
            (-10.0, -9.0, -25.0),
        ] {
            let x0 = Vector3::new(0.3, -0.2, 2.5);
            let f = |u: &SVector<f64, 3>| {
                let rd = reading(u[0], u[1], u[2].to_degrees());
                DiffDriveModel::apply(&x0, &m.increment(&rd))
            };
            let u = SVector::<f64, 3>::new(l, r, d.to_radians());
            let num = numerical_jacobian(f, &u, 1e-6);
            let ana =
                DiffDriveModel::jacobian_input(&x0) * m.jacobian_inputs_to_body(&reading(l, r, d));
            assert!((num - ana).abs().max() < 1e-8, "w {w}: {num} vs {ana}");
            let inc = m.increment(&reading(l, r, d));
            let fs = |x: &SVector<f64, 3>| DiffDriveModel::apply(x, &inc);
            let num = numerical_jacobian(fs, &x0, 1e-6);
            let ana = DiffDriveModel::jacobian_state(&x0, &inc);
            assert!((num - ana).abs().max() < 1e-8, "{num} vs {ana}");
        }
    }
}

#[test]
fn steering_only_yaw_is_the_bicycle_model() {
    // 20 RPM on 4 cm wheels for 0.1 s at δ = 20°: Δθ = Δs tan δ / L.
    let m = model(1.0);
    let (ds, dth) = m.arc(&reading(20.0, 20.0, 20.0));
    let want_ds = 20.0 / 60.0 * std::f64::consts::TAU * 0.04 * 0.1;
    assert!((ds - want_ds).abs() < 1e-15);
    assert!((dth - want_ds * 20f64.to_radians().tan() / 0.25).abs() < 1e-15);
}

#[test]
fn bad_parameters_name_the_field() {
    let g = RobotGeometry::default();
    let e = |r: Result<AckermannModel, SlamError>| r.expect_err("bad").to_string();
    assert!(e(AckermannModel::new(g, 0.0, 1.0, 0.1, 1.0)).contains("wheelbase_m"));
    assert!(e(AckermannModel::new(g, 0.25, -1.0, 0.1, 1.0)).contains("sigma_rpm"));
    assert!(e(AckermannModel::new(g, 0.25, 1.0, f64::NAN, 1.0)).contains("sigma_steer_deg"));
    assert!(e(AckermannModel::new(g, 0.25, 1.0, 0.1, 1.5)).contains("steer_weight"));
    let m = model(1.0);
    let bad = m.propagate(
        &Vector3::zeros(),
        &Matrix3::zeros(),
        &reading(1.0, 1.0, 95.0),
    );
    assert!(bad.expect_err("steer").to_string().contains("steer_deg"));
}

/// Mean NEES (3 DOF) of the propagated covariance over 60 Monte-Carlo runs of 150 windows
/// (15 s: straight, a left sweep to 20° and back, a right curve) inside the 95 % χ² band.
#[test]
fn covariance_is_consistent_by_nees_over_60_runs() {
    let runs = 60;
    for w in [1.0, 0.6] {
        let m = model(w);
        let truth_inputs: Vec<(f64, f64, f64)> = (0..150)
            .map(|k| {
                let t = k as f64 * 0.1;
                let d = if t < 3.0 {
                    0.0
                } else if t < 10.0 {
                    20.0 * ((t - 3.0) / 7.0 * std::f64::consts::PI).sin()
                } else {
                    -15.0
                };
                let h = 0.5 * 0.2 * d.to_radians().tan() / 0.25;
                (20.0 * (1.0 - h), 20.0 * (1.0 + h), d)
            })
            .collect();
        let mut truth = Vector3::zeros();
        for &(l, r, d) in &truth_inputs {
            truth = DiffDriveModel::apply(&truth, &m.increment(&reading(l, r, d)));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut sum = 0.0;
        for _ in 0..runs {
            let (mut x, mut p) = (Vector3::zeros(), Matrix3::zeros());
            for &(l, r, d) in &truth_inputs {
                let n = |rng: &mut ChaCha8Rng| -> f64 { StandardNormal.sample(rng) };
                let rd = reading(
                    l + 1.144 * n(&mut rng),
                    r + 1.144 * n(&mut rng),
                    d + 0.1 * n(&mut rng),
                );
                (x, p) = m.propagate(&x, &p, &rd).expect("propagate");
            }
            let mut e = x - truth;
            e[2] = crate::se2::wrap_angle(e[2]);
            sum += (e.transpose() * p.try_inverse().expect("P invertible") * e)[0];
        }
        let mean = sum / runs as f64;
        println!("w {w}: mean NEES {mean:.3} over {runs} runs (3 DOF)");
        let (lo, hi) = mean_nees_bounds(3, runs, 0.95).expect("bounds");
        assert!(
            lo <= mean && mean <= hi,
            "w {w}: mean NEES {mean} outside [{lo}, {hi}]"
        );
    }
}
