//! (2) Encoder statistics: mean and σ of the measured RPM over ≥ 10 000 windows, and the
//! quantization of noise-free readings.

mod common;

use sim::robot::encoder::Encoder;
use sim::simulation::Simulation;

fn mean_sigma(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, var.sqrt())
}

#[test]
fn encoder_noise_statistics_at_20_rpm() {
    // True wheel at exactly 20 RPM, 100 000 windows of 0.1 s, σ = 1.144 RPM (thesis §5.6).
    // Tick quantization (59.6 ticks per window → 59 or 60) adds a variance of
    // 0.4·0.6·(60/178.8)² = 0.027 RPM², i.e. an expected spread of 1.1558 RPM (+1.0 %).
    let mut enc = Encoder::new(1788, 1.144, sim::rng::stream(42, "encoder.left"));
    let dangle = 20.0 / 60.0 * std::f64::consts::TAU * 0.005;
    let mut rpm = Vec::new();
    for _ in 0..100_000 {
        for _ in 0..20 {
            enc.advance(dangle);
        }
        rpm.push(enc.close_window(0.1).1);
    }
    let (m, s) = mean_sigma(&rpm);
    eprintln!(
        "open-loop encoder: mean {m:.4} RPM, sigma {s:.4} RPM over {} windows",
        rpm.len()
    );
    assert!((m - 20.0).abs() < 0.02 * 20.0, "mean {m}");
    assert!((s - 1.144).abs() < 0.02 * 1.144, "sigma {s}");
    let q = 60.0 / 178.8;
    let expected = (1.144f64.powi(2) + 0.24 * q * q).sqrt();
    assert!(
        (s - expected).abs() < 0.01 * expected,
        "sigma {s} vs quantization-aware {expected}"
    );
}

#[test]
fn closed_loop_pid_holds_20_rpm_on_average() {
    // The full robot: Drive at 20 RPM for 1000 s (10 000 windows) through the 10 Hz PID.
    let text = common::scenario_text(
        "",
        "mode: Kinematic",
        "Drive(left_rpm: 20.0, right_rpm: 20.0, seconds: 1000.0)",
        "encoder_sigma_rpm: 1.144",
    );
    let sc = common::parse(&text).expect("valid");
    let mut sim = Simulation::new(&sc).expect("sim");
    let mut left = Vec::new();
    let mut right = Vec::new();
    while let Some(f) = sim.advance_frame() {
        for e in f.encoders {
            if e.t_s > 2.0 && e.t_s <= 1000.0 {
                left.push(e.left_rpm);
                right.push(e.right_rpm);
            }
        }
    }
    assert!(left.len() >= 9_970, "{} windows", left.len());
    let (ml, sl) = mean_sigma(&left);
    let (mr, sr) = mean_sigma(&right);
    eprintln!("closed loop: left mean {ml:.4} sigma {sl:.4}, right mean {mr:.4} sigma {sr:.4} over {} windows", left.len());
    assert!((ml - 20.0).abs() < 0.4 && (mr - 20.0).abs() < 0.4);
    // The measured spread contains the sensor noise plus the PID's reaction to it.
    assert!(sl > 1.144 * 0.98 && sl < 3.0 && sr > 1.144 * 0.98 && sr < 3.0);
}

#[test]
fn noise_free_readings_are_quantized() {
    let text = common::scenario_text(
        "",
        "mode: Kinematic",
        "Drive(left_rpm: 20.0, right_rpm: -35.0, seconds: 30.0)",
        "encoder_sigma_rpm: 0.0",
    );
    let sc = common::parse(&text).expect("valid");
    let mut sim = Simulation::new(&sc).expect("sim");
    let step = 60.0 / (1788.0 * 0.1);
    let mut n = 0;
    while let Some(f) = sim.advance_frame() {
        for e in f.encoders {
            assert!((e.dt_s - 0.1).abs() < 1e-12);
            for v in [e.left_rpm, e.right_rpm] {
                let k = v / step;
                assert!(
                    (k - k.round()).abs() < 1e-9,
                    "{v} RPM is not a multiple of {step}"
                );
            }
            n += 1;
        }
    }
    assert!(n >= 300);
}
