//! Whole runs: every scenario file completes without touching a wall; frames and encoder
//! windows stay synchronized at 10 Hz; waypoint following on dead reckoning; wheel-radius
//! calibration errors show up as odometry drift against ground truth.

mod common;

use sim::simulation::Simulation;
use sim::spec::scenario::Scenario;

#[test]
fn every_scenario_runs_collision_free_with_synchronized_frames() {
    let mut entries: Vec<_> = std::fs::read_dir(common::scenarios_dir())
        .expect("dir")
        .flatten()
        .map(|e| e.path())
        .collect();
    entries.sort();
    for p in entries.into_iter().filter(|p| common::is_robot_scenario(p)) {
        let sc = Scenario::from_path(&p).unwrap_or_else(|e| panic!("{e}"));
        let mut sim = Simulation::new(&sc).expect("sim");
        let mut frames = 0u64;
        let mut windows = 0usize;
        let mut touched = false;
        let mut last_t = -1.0;
        while let Some(f) = sim.advance_frame() {
            assert_eq!(f.index, frames);
            assert!(
                (f.t_s - f.index as f64 * 0.1).abs() < 1e-9,
                "frame {} at {}",
                f.index,
                f.t_s
            );
            assert_eq!(
                f.encoders.len(),
                usize::from(f.index > 0),
                "one 0.1 s window per 10 Hz frame"
            );
            for e in &f.encoders {
                assert!((e.t_s - f.t_s).abs() < 1e-12 && e.t_s > last_t);
                last_t = e.t_s;
            }
            windows += f.encoders.len();
            touched |= sim.in_contact();
            frames += 1;
        }
        assert!(sim.advance_frame().is_none());
        assert_eq!(sim.truth_track().samples().len() as u64, frames);
        let t = sim.truth();
        eprintln!(
            "{}: {frames} frames, {windows} windows, end ({:.3}, {:.3}, {:.1} deg)",
            sc.name,
            t.x_m,
            t.y_m,
            t.theta_rad.to_degrees()
        );
        assert!(!touched, "{} touched a wall", sc.name);
        assert!(frames > 50 && windows as u64 == frames - 1);
    }
}

#[test]
fn waypoints_follow_dead_reckoning() {
    let text = common::scenario_text(
        "",
        "mode: Kinematic",
        "Waypoints(points: [(1.0, 0.0), (1.0, 1.0), (0.0, 1.0)], rpm: 20.0)",
        "encoder_sigma_rpm: 0.0",
    );
    let sc = common::parse(&text).expect("valid");
    let mut sim = Simulation::new(&sc).expect("sim");
    while sim.advance_frame().is_some() {}
    let (p, o) = (sim.pose(), sim.odometry());
    eprintln!(
        "waypoints: truth end ({:.4}, {:.4}), odometry ({:.4}, {:.4})",
        p.x_m, p.y_m, o.x_m, o.y_m
    );
    // No noise: the errors are tick quantization and the overshoot while the motors stop.
    assert!((p.x_m - 0.0).abs() < 0.02 && (p.y_m - 1.0).abs() < 0.02);
    assert!((o.x_m - p.x_m).abs() < 5e-3 && (o.y_m - p.y_m).abs() < 5e-3);
}

#[test]
fn wheel_radius_error_makes_odometry_drift() {
    // The right wheel is 2 % larger than nominal: driving "straight" curves left in truth while
    // the robot's encoder odometry believes it went straight.
    let run = |scale: f64| {
        let text = common::scenario_text(
            "",
            "mode: Kinematic",
            "Straight(metres: 2.0, rpm: 20.0)",
            &format!("encoder_sigma_rpm: 0.0, wheel_radius_scale: (1.0, {scale})"),
        );
        let sc = common::parse(&text).expect("valid");
        let mut sim = Simulation::new(&sc).expect("sim");
        while sim.advance_frame().is_some() {}
        (sim.pose(), sim.odometry())
    };
    let (p0, o0) = run(1.0);
    let (p1, o1) = run(1.02);
    assert!(p0.y_m.abs() < 1e-3 && (p0.x_m - o0.x_m).abs() < 1e-3);
    assert!(o1.y_m.abs() < 1e-3, "odometry believes it went straight");
    // Right wheel rolls 2 % more: Δθ = 0.02 · 2 m / 0.2 m = 0.2 rad (Eq 2.26), y ≈ d·Δθ/2 ≈ 0.2 m.
    assert!(
        p1.theta_rad > 0.18 && p1.theta_rad < 0.22,
        "θ = {}",
        p1.theta_rad
    );
    assert!(p1.y_m > 0.17 && p1.y_m < 0.23, "y = {}", p1.y_m);
    let _ = o1;
}
