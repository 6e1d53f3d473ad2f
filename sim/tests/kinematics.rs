//! (1) Ideal kinematics vs the closed forms of Eq 2.25–2.30, and the Rapier slip model with
//! high friction vs the ideal model over a 1 m arc.

mod common;

use sim::robot::kinematics::{arc_update, Pose2};
use sim::simulation::Simulation;

const TRACK: f64 = 0.2;

fn integrate(p0: Pose2, vl: f64, vr: f64, t: f64, n: usize) -> Pose2 {
    let dt = t / n as f64;
    (0..n).fold(p0, |p, _| arc_update(p, vl * dt, vr * dt, TRACK))
}

#[test]
fn straight_segment_matches_closed_form() {
    let p0 = Pose2 {
        x_m: 0.3,
        y_m: -0.2,
        theta_rad: 0.4,
    };
    let p = integrate(p0, 0.0838, 0.0838, 12.0, 2400);
    let d = 0.0838 * 12.0;
    assert!((p.x_m - (0.3 + d * 0.4f64.cos())).abs() < 1e-6);
    assert!((p.y_m - (-0.2 + d * 0.4f64.sin())).abs() < 1e-6);
    assert!((p.theta_rad - 0.4).abs() < 1e-12);
}

#[test]
fn in_place_rotation_matches_closed_form() {
    // v_R = −v_L: pure rotation, ω = 2v/l (Eq 2.26), no translation.
    let p0 = Pose2 {
        x_m: 1.0,
        y_m: 2.0,
        theta_rad: -0.3,
    };
    let v = 0.0838;
    let p = integrate(p0, -v, v, 1.875, 375);
    assert!((p.x_m - 1.0).abs() < 1e-12 && (p.y_m - 2.0).abs() < 1e-12);
    assert!((p.theta_rad - (-0.3 + 2.0 * v / TRACK * 1.875)).abs() < 1e-12);
}

#[test]
fn arc_matches_closed_form_both_directions() {
    for &(vl, vr) in &[(0.07, 0.1), (0.1, 0.07), (-0.02, 0.09), (0.0, 0.05)] {
        let p0 = Pose2 {
            x_m: -0.5,
            y_m: 0.25,
            theta_rad: 1.1,
        };
        let t = 9.0;
        let p = integrate(p0, vl, vr, t, 1800);
        // Closed form: circle of radius r (Eq 2.25) about the ICC (Eq 2.27), angle ω t (Eq 2.26).
        let w = (vr - vl) / TRACK;
        let r = TRACK * (vl + vr) / (2.0 * (vr - vl));
        let (cx, cy) = (
            p0.x_m - r * p0.theta_rad.sin(),
            p0.y_m + r * p0.theta_rad.cos(),
        );
        let th = p0.theta_rad + w * t;
        let (x, y) = (cx + r * th.sin(), cy - r * th.cos());
        assert!(
            (p.x_m - x).abs() < 1e-6 && (p.y_m - y).abs() < 1e-6,
            "{vl} {vr}: {p:?} vs ({x}, {y})"
        );
        assert!((p.theta_rad - th).abs() < 1e-9);
    }
}

/// Runs a 1 m arc (radius 0.8 m) with given mode and friction; returns the truth trajectory.
fn arc_run(mode: &str, mu: f64) -> Vec<(f64, f64, f64)> {
    let text = common::scenario_text(
        "",
        &format!("mode: {mode}, friction_mu: {mu}, motor_tau_s: 0.05"),
        "Arc(radius_m: 0.8, degrees: 71.6197, rpm: 20.0)",
        "encoder_sigma_rpm: 1.144",
    );
    let sc = common::parse(&text).expect("valid scenario");
    let mut sim = Simulation::new(&sc).expect("sim");
    let mut out = Vec::new();
    while !sim.is_done() {
        sim.step();
        let p = sim.pose();
        out.push((p.x_m, p.y_m, p.theta_rad));
    }
    out
}

#[test]
fn slip_model_with_high_friction_follows_kinematics_over_a_1m_arc() {
    let kin = arc_run("Kinematic", 0.8);
    let dyn_ = arc_run("Dynamic", 50.0);
    assert_eq!(
        kin.len(),
        dyn_.len(),
        "same wheel speeds, same encoder-tick end condition"
    );
    let max_dev = kin
        .iter()
        .zip(&dyn_)
        .map(|(a, b)| (a.0 - b.0).hypot(a.1 - b.1))
        .fold(0.0, f64::max);
    let (x, y, _) = kin[kin.len() - 1];
    let path = {
        let mut s = 0.0;
        for w in kin.windows(2) {
            s += (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
        }
        s
    };
    eprintln!(
        "slip-vs-kinematic max deviation over a {path:.3} m arc: {:.3e} m (end {x:.3}, {y:.3})",
        max_dev
    );
    assert!(path > 0.99, "arc length {path}");
    assert!(max_dev < 1e-3, "max deviation {max_dev} m");
}

#[test]
fn low_friction_slips_and_lags_the_kinematic_model() {
    // μ = 0.02 cannot deliver the PID's start-up acceleration: the wheels slip, the body lags.
    let kin = arc_run("Kinematic", 0.8);
    let slip = arc_run("Dynamic", 0.002);
    let n = kin.len().min(slip.len()) - 1;
    let dev = (kin[n].0 - slip[n].0).hypot(kin[n].1 - slip[n].1);
    assert!(dev > 5e-3, "a slipping robot must lag (deviation {dev} m)");
}

proptest::proptest! {
    /// Rolling (dl, dr) in two pieces with the same ratio equals rolling it at once (the arc of
    /// Eq 2.30 composes), and the update agrees with the chord form of the same arc.
    #[test]
    fn arc_update_composes_and_matches_chord(
        x in -5.0f64..5.0, y in -5.0f64..5.0, th in -3.2f64..3.2,
        dl in -1.0f64..1.0, dr in -1.0f64..1.0, split in 0.05f64..0.95,
    ) {
        let p0 = Pose2 { x_m: x, y_m: y, theta_rad: th };
        let once = arc_update(p0, dl, dr, TRACK);
        let twice = arc_update(arc_update(p0, split * dl, split * dr, TRACK), (1.0 - split) * dl, (1.0 - split) * dr, TRACK);
        proptest::prop_assert!((once.x_m - twice.x_m).abs() < 1e-9 && (once.y_m - twice.y_m).abs() < 1e-9);
        proptest::prop_assert!((once.theta_rad - twice.theta_rad).abs() < 1e-12);
        // Chord form: length d·sin(Δθ/2)/(Δθ/2) at heading θ + Δθ/2.
        let dth = (dr - dl) / TRACK;
        let d = 0.5 * (dl + dr);
        let k = if dth.abs() < 1e-9 { d } else { d * (0.5 * dth).sin() / (0.5 * dth) };
        let (cx, cy) = (x + k * (th + 0.5 * dth).cos(), y + k * (th + 0.5 * dth).sin());
        proptest::prop_assert!((once.x_m - cx).abs() < 1e-9 && (once.y_m - cy).abs() < 1e-9);
    }
}
