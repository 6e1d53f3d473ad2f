//! Ackermann gates: the simulated car equals the bicycle model (ẋ = v cos θ, ẏ = v sin θ,
//! θ̇ = v tan δ / L about the rear axle) in ideal mode; its odometry model's covariance
//! (slam::odometry::ackermann) is consistent by NEES over 60 seeds of the simulated encoders;
//! `scenarios/ackermann_loop.ron` runs with the fused VO + odometry estimator (the rear axle
//! read as a differential drive of the rear track) within a gate set from measurement; bad
//! fields are errors naming them (the Rapier model of the car: `tests/ackermann_dynamic.rs`). `cargo test --release --test ackermann -- --nocapture` prints
//! the measurements.

use std::path::Path;

use nalgebra::{Matrix3, Vector3};
use sim::simulation::Simulation;
use sim::spec::scenario::Scenario;
use twin::runner::report::report;
use twin::runner::{run_vslam, RunOptions};

fn text() -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ackermann_loop.ron");
    std::fs::read_to_string(p).expect("scenario text")
}

fn parse(t: &str) -> Result<Scenario, String> {
    Scenario::from_str(t, "ackermann_loop", Path::new("scenarios")).map_err(|e| e.to_string())
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// RK4 of the bicycle ODE over `dt` with v and δ held.
fn rk4(p: Vector3<f64>, v: f64, delta: f64, l: f64, dt: f64) -> Vector3<f64> {
    let f = |x: &Vector3<f64>| Vector3::new(v * x.z.cos(), v * x.z.sin(), v * delta.tan() / l);
    let n = 8;
    let h = dt / n as f64;
    let mut x = p;
    for _ in 0..n {
        let k1 = f(&x);
        let k2 = f(&(x + 0.5 * h * k1));
        let k3 = f(&(x + 0.5 * h * k2));
        let k4 = f(&(x + h * k3));
        x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    x
}

#[test]
fn ideal_car_equals_the_bicycle_model_to_1e_6_m() {
    let t = text().replace("encoder_sigma_rpm: 1.1440", "encoder_sigma_rpm: 0.0");
    let sc = parse(&t).expect("scenario");
    let mut sim = Simulation::new(&sc).expect("sim");
    let p0 = sim.pose();
    let mut ode = Vector3::new(p0.x_m, p0.y_m, p0.theta_rad);
    let (mut worst, mut steps) = (0.0f64, 0);
    while !sim.is_done() && steps < 20_000 {
        sim.step();
        steps += 1;
        let (tr, delta) = (sim.truth(), sim.steer_angle_rad().expect("a car"));
        ode = rk4(ode, tr.v_mps, delta, 0.25, sim.dt_s());
        worst = worst.max((tr.x_m - ode.x).hypot(tr.y_m - ode.y));
    }
    println!("ideal car vs bicycle ODE over {steps} steps: worst {worst:.2e} m");
    assert!(steps > 10_000, "{steps}");
    assert!(worst < 1e-6, "{worst}");
}

/// The odometry model run on the simulated encoders of seeds 1–60 (rear wheels and steering
/// encoder, the SLAM's view): the final pose error against the truth (start frame) and its NEES.
fn odometry_runs(steer_weight: f64) -> (Vec<f64>, f64) {
    let mut errors = Vec::new();
    let mut nees = 0.0;
    let mut readings = Vec::new();
    for seed in 1..=60u64 {
        let mut sc = parse(&text()).expect("scenario");
        sc.seed = seed;
        let model = twin::bridge::ackermann_model(&sc, steer_weight)
            .expect("model")
            .expect("a car");
        let mut sim = Simulation::new(&sc).expect("sim");
        let start = sim.pose();
        let (mut x, mut p) = (Vector3::zeros(), Matrix3::zeros());
        while let Some(tick) = sim.advance_frame() {
            twin::bridge::ackermann_readings(&tick, &mut readings);
            for r in &readings {
                (x, p) = model.propagate(&x, &p, r).expect("propagate");
            }
        }
        let end = sim.pose();
        let t0 = Vector3::new(start.x_m, start.y_m, start.theta_rad);
        let t1 = Vector3::new(end.x_m, end.y_m, end.theta_rad);
        let truth = slam::se2::between(&t0, &t1);
        let mut e = x - truth;
        e.z = slam::se2::wrap_angle(e.z);
        errors.push(e.xy().norm());
        nees += (e.transpose() * p.try_inverse().expect("P") * e)[0];
    }
    (errors, nees / 60.0)
}

#[test]
fn odometry_covariance_is_consistent_over_60_seeds() {
    let (lo, hi) = slam::filter::mean_nees_bounds(3, 60, 0.95).expect("band");
    for w in [1.0, 0.0] {
        let (errors, mean) = odometry_runs(w);
        println!(
            "steer weight {w}: final position error median {:.2} cm, max {:.2} cm; mean NEES \
             {mean:.3} (band [{lo:.3}, {hi:.3}])",
            100.0 * median(errors.clone()),
            100.0 * errors.iter().copied().fold(0.0, f64::max)
        );
        assert!(lo <= mean && mean <= hi, "w {w}: mean NEES {mean}");
        // Measured: steering yaw (w 1) median 0.69 cm (NEES 2.76), rear wheels' yaw (w 0)
        // 8.39 cm (NEES 2.88): the steering encoder is the far better yaw source. 1.5× gates.
        let want = if w == 1.0 { 0.0069 } else { 0.0839 };
        let m = median(errors);
        assert!(
            m <= 1.5 * want && m >= want / 1.5,
            "w {w}: median error {m}"
        );
    }
}

#[test]
fn ackermann_loop_runs_with_the_fused_estimator_within_its_gate() {
    let mut fused = Vec::new();
    let mut odo = Vec::new();
    for seed in 1..=5u64 {
        let opts = RunOptions {
            seed: Some(seed),
            ..Default::default()
        };
        let rec = run_vslam(parse(&text()).expect("scenario"), &opts).expect("run");
        let r = report(&rec, 10);
        fused.push(r.ate_rmse_m);
        odo.push(r.ate_rmse_odometry_m);
    }
    println!(
        "ackermann_loop ATE fused cm: {:.2?}",
        fused.iter().map(|v| 100.0 * v).collect::<Vec<_>>()
    );
    println!(
        "ackermann_loop ATE odometry cm: {:.2?}",
        odo.iter().map(|v| 100.0 * v).collect::<Vec<_>>()
    );
    // Measured (seeds 1–5): fused 2.96, 5.02, 1.77, 2.08, 2.70 cm → median 2.70 cm; the rear
    // axle's dead reckoning alone 7.89, 8.27, 2.39, 2.75, 3.38 cm → median 3.38 cm. Gate:
    // within 1.5× of the measured median either way, and the fusion beats dead reckoning.
    let (m, mo) = (median(fused), median(odo));
    assert!(m <= 1.5 * 0.0270, "median fused ATE {m}");
    assert!(m >= 0.0270 / 1.5, "median fused ATE {m}: stale figure");
    assert!(m < mo, "fused {m} vs odometry {mo}");
}

#[test]
fn bad_ackermann_fields_are_errors_naming_the_field() {
    let t = text();
    let cases = [
        (
            "wheelbase_m: 0.25",
            "wheelbase_m: 0.0",
            "robot.kind.Ackermann.wheelbase_m",
        ),
        (
            "wheelbase_m: 0.25",
            "wheelbase_m: -1.0",
            "robot.kind.Ackermann.wheelbase_m",
        ),
        (
            "max_steer_deg: 30.0",
            "max_steer_deg: 0.0",
            "robot.kind.Ackermann.max_steer_deg",
        ),
        (
            "max_steer_deg: 30.0",
            "max_steer_deg: 80.0",
            "robot.kind.Ackermann.max_steer_deg",
        ),
        (
            "steer_rate_deg_s: 60.0",
            "steer_rate_deg_s: 0.0",
            "robot.kind.Ackermann.steer_rate_deg_s",
        ),
        (
            "steer_deg: 20.0",
            "steer_deg: 35.0",
            "motion[0].steps[1].steer_deg",
        ),
        ("rpm: 0.0", "rpm: 1000.0", "motion[1].rpm"),
        (
            "Steer(steer_deg: 0.0, rpm: 0.0, seconds: 0.5)",
            "Straight(metres: 1.0, rpm: 20.0)",
            "motion[1]",
        ),
    ];
    for (from, to, field) in cases {
        assert!(t.contains(from), "{from}");
        let e = parse(&t.replacen(from, to, 1)).expect_err(to);
        assert!(e.contains(field), "{to}: {e}");
    }
    // Steer on a differential drive.
    let d = t.replace(
        "kind: Ackermann(wheelbase_m: 0.25, max_steer_deg: 30.0, steer_rate_deg_s: 60.0),",
        "",
    );
    let e = parse(&d).expect_err("diff drive");
    assert!(
        e.contains("motion[0].steps[0]") && e.contains("Ackermann"),
        "{e}"
    );
}
