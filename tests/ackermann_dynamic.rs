//! The Ackermann car's Rapier model (`mode: Dynamic`, `sim::robot::car_dynamics`): at low speed
//! it equals the kinematic bicycle (ẋ = v cos θ, ẏ = v sin θ, θ̇ = v tan δ / L about the rear
//! axle) on `scenarios/ackermann_loop.ron`; past the tyres' friction it slides with its
//! acceleration within μ g; it is deterministic. `cargo test --release --test
//! ackermann_dynamic -- --nocapture` prints the measurements.

use std::path::Path;

use sim::simulation::Simulation;
use sim::spec::scenario::Scenario;

fn text() -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ackermann_loop.ron");
    std::fs::read_to_string(p).expect("scenario text")
}

fn parse(t: &str) -> Result<Scenario, String> {
    Scenario::from_str(t, "ackermann_loop", Path::new("scenarios")).map_err(|e| e.to_string())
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
