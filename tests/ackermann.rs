//! Ackermann gates: the simulated car equals the bicycle model (ẋ = v cos θ, ẏ = v sin θ,
//! θ̇ = v tan δ / L about the rear axle) in ideal mode; its odometry model's covariance
//! (slam::odometry::ackermann) is consistent by NEES over 60 seeds of the simulated encoders;
//! `scenarios/ackermann_loop.ron` runs with the fused VO + odometry estimator (the rear axle
//! read as a differential drive of the rear track) within a gate set from measurement; the
//! Rapier model of the car (`mode: Dynamic`) equals the kinematic one at low speed and keeps
//! its acceleration within μ g when it slides; bad fields are errors naming them. `cargo test --release --test ackermann -- --nocapture` prints
//! the measurements.

use std::path::Path;

use nalgebra::{Matrix3, Vector3};
use sim::scenario::Scenario;
use sim::simulation::Simulation;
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

/// The same scenario text in `Dynamic` mode (Rapier chassis, tyre grip of
/// `sim::robot::car_dynamics`).
fn dynamic(t: &str) -> String {
    t.replace("mode: Kinematic,", "mode: Dynamic,")
}

#[test]
fn dynamic_car_at_low_speed_equals_the_kinematic_bicycle() {
    // ackermann_loop at 20 RPM (v 0.084 m/s, lateral acceleration v² tan δ / L = 0.010 m/s²
    // in the turns, far below μ g = 7.8 m/s²): no tyre slips, so the Rapier chassis should
    // follow the bicycle arc of the kinematic car; the wheel commands are the same in both (the
    // motors do not feel the load), and what differs is Rapier's f32 state.
    let t = text().replace("encoder_sigma_rpm: 1.1440", "encoder_sigma_rpm: 0.0");
    let mut kin = Simulation::new(&parse(&t).expect("scenario")).expect("sim");
    let mut dy = Simulation::new(&parse(&dynamic(&t)).expect("scenario")).expect("sim");
    let (mut worst_m, mut worst_rad, mut steps) = (0.0f64, 0.0f64, 0);
    while !kin.is_done() && steps < 20_000 {
        kin.step();
        dy.step();
        steps += 1;
        let (a, b) = (kin.pose(), dy.pose());
        worst_m = worst_m.max((a.x_m - b.x_m).hypot(a.y_m - b.y_m));
        worst_rad = worst_rad.max(slam::se2::wrap_angle(a.theta_rad - b.theta_rad).abs());
    }
    println!(
        "dynamic vs kinematic car over {steps} steps: worst {worst_m:.2e} m, {:.2e}°",
        worst_rad.to_degrees()
    );
    assert!(steps > 10_000, "{steps}");
    assert_eq!(dy.collisions(), 0);
    // Measured over the 13 269 steps: worst 1.68e-4 m and 5.50e-4°; bounds 1.5× those.
    assert!(worst_m < 2.5e-4, "{worst_m}");
    assert!(worst_rad.to_degrees() < 8.3e-4, "{worst_rad}");
}

/// A steady left turn at full lock (30°) and 80 RPM (v 0.335 m/s: v² tan δ / L = 0.26 m/s²;
/// the outer rear wheel turns at 98.5 RPM of the 100 the motor can)
/// on a floor of friction μ from the middle of the ackermann_loop room, 3 s. Returns the
/// largest acceleration magnitude of the rear axle (second differences over 0.05 s), the mean
/// ratio of the yaw rate to the wheels' kinematic v tan δ / L over the last second, the mean
/// side-slip angle of the rear axle β = atan2(v_lateral, v_forward) over that second (0 for
/// the bicycle model), degrees, and the collisions.
fn full_lock_turn(mu: f64) -> (f64, f64, f64, u64) {
    let t = dynamic(&text())
        .replace("start: (x_m: 0.3, y_m: -0.3", "start: (x_m: 0.5, y_m: 0.2")
        .replace(
            "mode: Dynamic,",
            &format!("mode: Dynamic, friction_mu: {mu:?},"),
        );
    let t = twin::scenario::replace_motion(&t, "[Steer(steer_deg: 30.0, rpm: 80.0, seconds: 3.0)]")
        .expect("motion");
    let mut sim = Simulation::new(&parse(&t).expect("scenario")).expect("sim");
    let dt = sim.dt_s();
    let k = (0.05 / dt).round() as usize;
    let mut pos: Vec<(f64, f64)> = Vec::new();
    let (mut a_max, mut ratio_sum, mut beta_sum, mut ratio_n) = (0.0f64, 0.0, 0.0, 0usize);
    let wheel_v = 80.0 / 60.0 * std::f64::consts::PI * 0.08;
    let yaw_kin = wheel_v * 30f64.to_radians().tan() / 0.25;
    while !sim.is_done() {
        let theta_before = sim.pose().theta_rad;
        sim.step();
        let p = sim.pose();
        pos.push((p.x_m, p.y_m));
        let n = pos.len();
        let time = n as f64 * dt;
        // After the servo has reached full lock and the motor its speed (≥ 1 s).
        if time >= 1.0 && n > 2 * k {
            let (a, b, c) = (pos[n - 1 - 2 * k], pos[n - 1 - k], pos[n - 1]);
            let h2 = (k as f64 * dt).powi(2);
            let acc = ((a.0 - 2.0 * b.0 + c.0) / h2).hypot((a.1 - 2.0 * b.1 + c.1) / h2);
            a_max = a_max.max(acc);
        }
        if time >= 2.0 {
            ratio_sum += sim.truth().omega_radps / yaw_kin;
            let (b, c) = (pos[n - 2], pos[n - 1]);
            // The step's chord is along the heading halfway through it.
            let mid = theta_before + 0.5 * slam::se2::wrap_angle(p.theta_rad - theta_before);
            let (sn, cs) = mid.sin_cos();
            let (vx, vy) = (c.0 - b.0, c.1 - b.1);
            beta_sum += (-sn * vx + cs * vy).atan2(cs * vx + sn * vy);
            ratio_n += 1;
        }
    }
    let n = ratio_n.max(1) as f64;
    (
        a_max,
        ratio_sum / n,
        (beta_sum / n).to_degrees(),
        sim.collisions(),
    )
}

#[test]
fn dynamic_car_at_full_lock_slides_within_mu_g() {
    let g = 9.80665;
    for mu in [0.8, 0.02] {
        let (a, yaw, beta, hits) = full_lock_turn(mu);
        println!(
            "full lock at 80 RPM, μ {mu}: largest acceleration {a:.4} m/s² (μ g {:.4}), \
             yaw rate / kinematic {yaw:.4}, rear side-slip {beta:.2e}°, collisions {hits}",
            mu * g
        );
        assert_eq!(hits, 0, "μ {mu}");
        // Newton: the floor can push the car by at most μ m g in total.
        assert!(a <= mu * g * 1.02, "μ {mu}: {a} m/s²");
        if mu == 0.8 {
            // Grip: the bicycle model's yaw rate (measured 1.0065× the nominal 80 RPM's, the
            // wheel PID's speed error) and no side-slip (measured −2.0e-4°).
            assert!((0.995..1.02).contains(&yaw), "{yaw}");
            assert!(beta.abs() < 3e-4, "{beta}°");
        } else {
            // The demanded 0.26 m/s² exceeds μ g = 0.196 m/s²: the tyres saturate (largest
            // acceleration measured 0.163 m/s², 0.83 μ g: the rear axle's 80 % share of the
            // load is spent first) and the driven rear slides out: power oversteer, yaw rate
            // measured 1.445× the kinematic one, rear side-slip −31.9°.
            assert!(a >= 0.7 * mu * g, "{a}");
            assert!((1.3..1.6).contains(&yaw), "{yaw}");
            assert!((-40.0..-25.0).contains(&beta), "{beta}°");
        }
    }
}

#[test]
fn dynamic_car_is_deterministic() {
    let t = dynamic(&text());
    let run = || {
        let mut sim = Simulation::new(&parse(&t).expect("scenario")).expect("sim");
        let mut ticks = Vec::new();
        while let Some(tick) = sim.advance_frame() {
            ticks.push(tick);
        }
        ticks
    };
    let (a, b) = (run(), run());
    assert!(a.len() > 500, "{}", a.len());
    assert_eq!(a, b);
}
