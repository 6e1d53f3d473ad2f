//! Incremental wheel encoder: ticks from the TRUE wheel rotation, noisy RPM per window.
//!
//! ticks = ⌊θ_wheel / 2π · N⌋ (N = 1788 ticks per wheel turn, thesis §5.6), counted whatever the
//! wheel does on the ground (a slipping wheel keeps counting). Each window of Δt (0.1 s)
//! reports the measured speed RPM = Δticks · 60 / (N · Δt) + n, n ~ N(0, σ²) (thesis: σ =
//! 1.1440 RPM), drawn from the encoder's own seeded stream. The robot only ever sees these
//! readings, never the truth.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// One wheel's encoder.
#[derive(Debug, Clone)]
pub struct Encoder {
    ticks_per_rev: f64,
    sigma_rpm: f64,
    angle_rad: f64,
    ticks: i64,
    window_start_ticks: i64,
    rng: ChaCha8Rng,
}

impl Encoder {
    /// An encoder at zero with its noise stream.
    pub fn new(ticks_per_rev: u32, sigma_rpm: f64, rng: ChaCha8Rng) -> Self {
        Encoder {
            ticks_per_rev: f64::from(ticks_per_rev.max(1)),
            sigma_rpm,
            angle_rad: 0.0,
            ticks: 0,
            window_start_ticks: 0,
            rng,
        }
    }

    /// Adds a true wheel rotation (radians, signed) and updates the tick count.
    pub fn advance(&mut self, dangle_rad: f64) {
        self.angle_rad += dangle_rad;
        self.ticks = (self.angle_rad / std::f64::consts::TAU * self.ticks_per_rev).floor() as i64;
    }

    /// Cumulative tick count (what the robot reads at any time).
    pub fn ticks(&self) -> i64 {
        self.ticks
    }

    /// True cumulative wheel angle, radians (ground truth, not visible to the robot).
    pub fn true_angle_rad(&self) -> f64 {
        self.angle_rad
    }

    /// The RPM quantization step for a window of `dt_s`: 60 / (N · Δt).
    pub fn rpm_step(&self, dt_s: f64) -> f64 {
        60.0 / (self.ticks_per_rev * dt_s)
    }

    /// Closes the current window of length `dt_s`: returns (cumulative ticks, measured RPM).
    pub fn close_window(&mut self, dt_s: f64) -> (i64, f64) {
        let d = (self.ticks - self.window_start_ticks) as f64;
        self.window_start_ticks = self.ticks;
        let mut rpm = if dt_s > 0.0 {
            d * self.rpm_step(dt_s)
        } else {
            0.0
        };
        if self.sigma_rpm > 0.0 {
            let n: f64 = self.rng.sample(StandardNormal);
            rpm += self.sigma_rpm * n;
        }
        (self.ticks, rpm)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_follow_true_angle_both_directions() {
        let mut e = Encoder::new(1788, 0.0, crate::rng::stream(1, "e"));
        e.advance(std::f64::consts::TAU * 2.5);
        assert_eq!(e.ticks(), 4470);
        let (t, rpm) = e.close_window(1.0);
        assert_eq!(t, 4470);
        assert!((rpm - 4470.0 * 60.0 / 1788.0).abs() < 1e-9);
        e.advance(-std::f64::consts::TAU * 3.0);
        assert_eq!(e.ticks(), -894);
    }
}
