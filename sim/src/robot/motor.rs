//! First-order DC motor model: duty (PWM %) → wheel angular speed.
//!
//! Steady-state wheel speed is proportional to duty: ω_ss = (duty/100) · max_rpm · 2π/60; the
//! speed follows it with time constant τ: dω/dt = (ω_ss − ω)/τ. Each step is integrated
//! exactly for piecewise-constant duty: ω(t+Δt) = ω_ss + (ω − ω_ss) e^(−Δt/τ), and the wheel
//! turns by ∫ω dt = ω_ss Δt + (ω − ω_ss) τ (1 − e^(−Δt/τ)). The motor is stiff: ground load does
//! not slow it (a stalled robot's wheels keep spinning and slip).

/// One wheel's motor.
#[derive(Debug, Clone, PartialEq)]
pub struct Motor {
    max_rpm: f64,
    tau_s: f64,
    omega_radps: f64,
}

impl Motor {
    /// A motor at rest. `tau_s` ≤ 0 means an ideal (instant) motor.
    pub fn new(max_rpm: f64, tau_s: f64) -> Self {
        Motor {
            max_rpm,
            tau_s,
            omega_radps: 0.0,
        }
    }

    /// Current wheel angular speed, rad/s.
    pub fn omega_radps(&self) -> f64 {
        self.omega_radps
    }

    /// Current wheel speed, RPM.
    pub fn rpm(&self) -> f64 {
        self.omega_radps * 60.0 / std::f64::consts::TAU
    }

    /// Sets the wheel speed directly (tests, initial conditions), rad/s.
    pub fn set_omega(&mut self, omega_radps: f64) {
        self.omega_radps = omega_radps;
    }

    /// Advances by `dt_s` at constant signed `duty_pct` (−100…100); returns the wheel rotation
    /// angle over the step, radians.
    pub fn step(&mut self, duty_pct: f64, dt_s: f64) -> f64 {
        let w_ss = duty_pct / 100.0 * self.max_rpm * std::f64::consts::TAU / 60.0;
        if self.tau_s <= 0.0 {
            self.omega_radps = w_ss;
            return w_ss * dt_s;
        }
        let decay = (-dt_s / self.tau_s).exp();
        let d0 = self.omega_radps - w_ss;
        let angle = w_ss * dt_s + d0 * self.tau_s * (1.0 - decay);
        self.omega_radps = w_ss + d0 * decay;
        angle
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_step_response() {
        let mut m = Motor::new(100.0, 0.05);
        let mut angle = 0.0;
        for _ in 0..200 {
            angle += m.step(20.0, 0.001);
        }
        // ω(t) = ω_ss (1 − e^{−t/τ}); θ(t) = ω_ss (t − τ (1 − e^{−t/τ})), t = 0.2 s.
        let w_ss = 20.0 * std::f64::consts::TAU / 60.0;
        let e = (-0.2f64 / 0.05).exp();
        assert!((m.omega_radps() - w_ss * (1.0 - e)).abs() < 1e-12);
        assert!((angle - w_ss * (0.2 - 0.05 * (1.0 - e))).abs() < 1e-12);
        assert!(
            (Motor::new(100.0, 0.0).step(50.0, 0.1) - 50.0 * std::f64::consts::TAU / 60.0 * 0.1)
                .abs()
                < 1e-12
        );
    }
}
