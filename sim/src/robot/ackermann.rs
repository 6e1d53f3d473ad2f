//! The Ackermann (car-like) vehicle: bicycle kinematics about the rear axle, a rate-limited
//! steering actuator, an open rear differential and a steering-angle encoder (thesis §2.2).
//!
//! Bicycle model (thesis §2.2, the Ackermann model with the two front wheels lumped into one),
//! reference point the rear-axle midpoint: ẋ = v cos θ, ẏ = v sin θ, θ̇ = v tan δ / L, with v
//! the rear-axle speed, δ the steering angle and L the wheelbase. The servo updates δ once per
//! physics step (zero-order hold): δ ← clamp(δ + clamp(δ* − δ, ±ρ Δt), ±δ_max), ρ the rate
//! limit. With δ and v constant over the step the motion is an exact arc of curvature
//! κ = tan δ / L: Δθ = κ Δs and, in the start-of-step body frame, Δx = Δs sinc Δθ,
//! Δy = Δs (1 − cos Δθ)/Δθ (the same arc as Eq 2.28–2.30 of the differential drive).
//! The rear wheels are an unsteered axle of track b rolling without slip, so the open
//! differential splits the drive into Δs_L = Δs (1 − b κ / 2), Δs_R = Δs (1 + b κ / 2), which
//! the wheel encoders count. The steering encoder reports, per encoder window, the window's mean
//! angle plus Gaussian noise (its own seeded stream), quantized to its resolution: with σ about
//! one count the quantization is dithered, so its error is close to white with variance q²/12
//! (quantizing before the noise would make it a constant bias at a held angle).
//! Frames: world x forward, y left, z up; δ > 0 steers left (counter-clockwise).

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::kinematics::Pose2;
use crate::spec::robot::AckermannSpec;

/// Pose after the rear axle rolls `ds_m` with the steering held at `delta_rad` (exact arc).
pub fn bicycle_update(pose: Pose2, ds_m: f64, delta_rad: f64, wheelbase_m: f64) -> Pose2 {
    let dtheta = ds_m * delta_rad.tan() / wheelbase_m;
    let (dx, dy) = if dtheta.abs() < 1e-9 {
        // Taylor series of sinc and (1 − cos)/a: truncation below 1e-19 of ds here.
        (
            ds_m * (1.0 - dtheta * dtheta / 6.0),
            ds_m * dtheta / 2.0 * (1.0 - dtheta * dtheta / 12.0),
        )
    } else {
        (
            ds_m * dtheta.sin() / dtheta,
            ds_m * (1.0 - dtheta.cos()) / dtheta,
        )
    };
    let (s, c) = pose.theta_rad.sin_cos();
    Pose2 {
        x_m: pose.x_m + c * dx - s * dy,
        y_m: pose.y_m + s * dx + c * dy,
        theta_rad: pose.theta_rad + dtheta,
    }
}

/// Rear wheel ground distances (left, right) for an axle travel `ds_m` at steering `delta_rad`.
pub fn rear_wheel_distances(
    ds_m: f64,
    delta_rad: f64,
    wheelbase_m: f64,
    track_m: f64,
) -> (f64, f64) {
    let h = 0.5 * track_m * delta_rad.tan() / wheelbase_m;
    (ds_m * (1.0 - h), ds_m * (1.0 + h))
}

/// The steering servo and its encoder.
#[derive(Debug, Clone)]
pub struct Steering {
    spec: AckermannSpec,
    angle_rad: f64,
    window_sum_rad: f64,
    window_steps: u64,
    rng: ChaCha8Rng,
}

impl Steering {
    /// Steering straight ahead, with the encoder's noise stream.
    pub fn new(spec: AckermannSpec, rng: ChaCha8Rng) -> Self {
        Steering {
            spec,
            angle_rad: 0.0,
            window_sum_rad: 0.0,
            window_steps: 0,
            rng,
        }
    }

    /// The vehicle's geometry.
    pub fn spec(&self) -> &AckermannSpec {
        &self.spec
    }

    /// True steering angle δ now, radians (ground truth).
    pub fn angle_rad(&self) -> f64 {
        self.angle_rad
    }

    /// One servo update toward `target_rad` over `dt_s` (rate-limited, then clamped); returns
    /// the angle held over the step.
    pub fn step(&mut self, target_rad: f64, dt_s: f64) -> f64 {
        let max = self.spec.max_steer_deg.to_radians();
        let rate = self.spec.steer_rate_deg_s.to_radians() * dt_s;
        let d = (target_rad.clamp(-max, max) - self.angle_rad).clamp(-rate, rate);
        self.angle_rad = (self.angle_rad + d).clamp(-max, max);
        self.window_sum_rad += self.angle_rad;
        self.window_steps += 1;
        self.angle_rad
    }

    /// Closes an encoder window: the window's mean angle plus the sensor's noise, then quantized
    /// to the resolution (the noise is in the analogue front end, before the digital count),
    /// degrees.
    pub fn close_window(&mut self) -> f64 {
        let mean = if self.window_steps > 0 {
            self.window_sum_rad / self.window_steps as f64
        } else {
            self.angle_rad
        };
        self.window_sum_rad = 0.0;
        self.window_steps = 0;
        let mut deg = mean.to_degrees();
        if self.spec.steer_sigma_deg > 0.0 {
            let n: f64 = self.rng.sample(StandardNormal);
            deg += self.spec.steer_sigma_deg * n;
        }
        let q = self.spec.steer_resolution_deg;
        if q > 0.0 {
            (deg / q).round() * q
        } else {
            deg
        }
    }
}

#[cfg(test)]
#[path = "ackermann_tests.rs"]
mod tests;
