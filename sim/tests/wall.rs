//! (3) A robot driven into a wall stops at it, never passes it, and its encoders keep
//! counting the slipping wheels.

mod common;

use sim::simulation::Simulation;

#[test]
fn robot_stops_at_wall_while_wheels_slip() {
    // Wall across the path at x = 1.0 m; footprint radius 0.12 m; 25 s at 30 RPM ≈ 3 m demanded.
    let text = common::scenario_text(
        "(points: [(1.0, -2.0), (1.0, 2.0)], height_m: 0.5, texture: Uniform(gray: 100))",
        "footprint_radius_m: 0.12",
        "Drive(left_rpm: 30.0, right_rpm: 30.0, seconds: 25.0)",
        "encoder_sigma_rpm: 1.144",
    );
    let sc = common::parse(&text).expect("valid");
    let mut sim = Simulation::new(&sc).expect("sim");
    let mut max_x = f64::MIN;
    let mut at_15 = None;
    while !sim.is_done() {
        sim.step();
        max_x = max_x.max(sim.pose().x_m);
        if (sim.time_s() - 15.0).abs() < 1e-9 {
            at_15 = Some((sim.pose(), sim.encoder_ticks()));
        }
    }
    let (p15, t15) = at_15.expect("reached t = 15 s");
    let (p, t) = (sim.pose(), sim.encoder_ticks());
    eprintln!(
        "max x {max_x:.5} m (limit {:.3}); ticks 15 s -> 25 s: {:?} -> {:?}",
        1.0 - 0.12,
        t15,
        t
    );
    assert!(
        max_x <= 1.0 - 0.12 + 2e-3,
        "passed into the wall: x = {max_x}"
    );
    assert!(
        p.x_m > 1.0 - 0.12 - 5e-3,
        "did not reach the wall: x = {}",
        p.x_m
    );
    assert!(sim.in_contact());
    // Stalled body, spinning wheels: ≈ 30 RPM × 10 s = 8940 ticks while the body barely moves.
    assert!((p.x_m - p15.x_m).abs() < 1e-3 && p.y_m.abs() < 0.05);
    assert!(
        t.0 - t15.0 > 8500 && t.1 - t15.1 > 8500,
        "{:?} vs {:?}",
        t,
        t15
    );
}
