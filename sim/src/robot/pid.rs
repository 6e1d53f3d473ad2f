//! Wheel-speed PID controller, velocity (incremental) form, run at the encoder rate (10 Hz).
//!
//! The controller works on speed magnitudes with the direction taken from the set point: with
//! e_k = |r| − sign(r)·y_k (y = measured RPM from the encoder), trapezoidal integral
//! I_k = I_{k−1} + (e_k + e_{k−1})/2 · Δt and derivative D_k = (e_k − e_{k−1})/Δt, the duty
//! magnitude moves by Δu = kp e_k + ki I_k + kd D_k and is clamped to [min_duty, max_duty]
//! (thesis: kp 0.85, ki 0.01, kd 0.11, 10–100 %). The applied duty is sign(r)·u; a zero set
//! point gives zero duty. On a new set point the duty restarts from the feed-forward value
//! |r|/max_rpm·100 and the integral and error memory are cleared (no derivative kick); a speed
//! change in the same direction is bumpless.
//!
//! Stability note: with the thesis gains the loop is stable for motor time constants of about
//! 0.02 s and more (default 0.05 s); an (almost) instant motor makes it oscillate between the
//! duty limits, because kd/Δt = 1.1 acts on a one-window measurement delay.

use crate::spec::robot::PidSpec;

/// One wheel's speed controller.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelPid {
    gains: PidSpec,
    max_rpm: f64,
    target_rpm: f64,
    duty_mag_pct: f64,
    integral: f64,
    e_prev: Option<f64>,
}

impl WheelPid {
    /// A controller with zero set point.
    pub fn new(gains: PidSpec, max_rpm: f64) -> Self {
        WheelPid {
            gains,
            max_rpm,
            target_rpm: 0.0,
            duty_mag_pct: 0.0,
            integral: 0.0,
            e_prev: None,
        }
    }

    /// Current set point, RPM (signed).
    pub fn target_rpm(&self) -> f64 {
        self.target_rpm
    }

    /// Changes the set point (RPM, signed). An unchanged set point keeps the controller state;
    /// a change of speed in the same direction is bumpless (the duty shifts by the feed-forward
    /// difference, the integral is kept, the derivative memory cleared); a change of direction
    /// or a stop resets the controller.
    pub fn set_target(&mut self, rpm: f64) {
        if rpm == self.target_rpm {
            return;
        }
        let same_dir =
            rpm != 0.0 && self.target_rpm != 0.0 && rpm.signum() == self.target_rpm.signum();
        if same_dir {
            let shift = (rpm.abs() - self.target_rpm.abs()) / self.max_rpm * 100.0;
            self.duty_mag_pct = self.clamp(self.duty_mag_pct + shift);
        } else {
            self.integral = 0.0;
            self.duty_mag_pct = if rpm == 0.0 {
                0.0
            } else {
                self.clamp(rpm.abs() / self.max_rpm * 100.0)
            };
        }
        self.target_rpm = rpm;
        self.e_prev = None;
    }

    fn clamp(&self, u: f64) -> f64 {
        u.clamp(self.gains.min_duty_pct, self.gains.max_duty_pct)
    }

    /// One control update with the measured wheel speed over the last `dt_s`; returns the new
    /// signed duty, %.
    pub fn update(&mut self, measured_rpm: f64, dt_s: f64) -> f64 {
        if self.target_rpm == 0.0 || dt_s.is_nan() || dt_s <= 0.0 || !measured_rpm.is_finite() {
            return self.duty_pct();
        }
        let dir = self.target_rpm.signum();
        let e = self.target_rpm.abs() - dir * measured_rpm;
        let e_prev = self.e_prev.unwrap_or(e);
        self.integral += 0.5 * (e + e_prev) * dt_s;
        let du =
            self.gains.kp * e + self.gains.ki * self.integral + self.gains.kd * (e - e_prev) / dt_s;
        self.duty_mag_pct = self.clamp(self.duty_mag_pct + du);
        self.e_prev = Some(e);
        self.duty_pct()
    }

    /// Current signed duty, %.
    pub fn duty_pct(&self) -> f64 {
        if self.target_rpm == 0.0 {
            0.0
        } else {
            self.target_rpm.signum() * self.duty_mag_pct
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn increments_and_clamps() {
        let g = PidSpec::default();
        let mut p = WheelPid::new(g, 100.0);
        p.set_target(-20.0);
        assert_eq!(p.duty_pct(), -20.0);
        // Measured −15 RPM: e = 5, first update has no derivative: Δu = 0.85·5 + 0.01·(5·0.1).
        let d = p.update(-15.0, 0.1);
        assert!((d + (20.0 + 0.85 * 5.0 + 0.01 * 0.5)).abs() < 1e-12);
        // Far too fast: clamped at the 10 % floor.
        for _ in 0..5 {
            p.update(-90.0, 0.1);
        }
        assert_eq!(p.duty_pct(), -10.0);
        p.set_target(0.0);
        assert_eq!(p.update(3.0, 0.1), 0.0);
    }
}
