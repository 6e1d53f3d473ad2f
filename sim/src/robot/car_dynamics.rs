//! Tyre–floor grip of the Ackermann car in `Dynamic` mode: bounded rear-axle and front-wheel
//! impulses on the Rapier chassis (rear-wheel drive, the steered front wheels lumped into one as
//! in the bicycle model, thesis §2.2).
//!
//! Body frame at the rear-axle midpoint (x forward, y left), which is also the chassis body's
//! centre of mass in Rapier (the point the twin's pose and footprint disc use). Two contacts:
//! - the driven rear axle at (0, 0): it tries to give that point the velocity the wheels'
//!   surface speed s demands, impulse J_r ∈ ℝ² bounded by the friction circle
//!   |J_r| ≤ μ N_r Δt;
//! - the steered front wheel at (L, 0), rolling freely along its heading δ: only a lateral
//!   impulse f along n = (−sin δ, cos δ), bounded |f| ≤ μ N_f Δt.
//!
//! The loads split the weight m g by the drive axle's share: N_r = m g · `rear_load_fraction`,
//! N_f = m g − N_r (statics of a centre of mass ahead of the rear axle; the inertia is the
//! chassis disc's about the rear axle, a simplification the module keeps).
//!
//! Within the bounds the chassis gets exactly the bicycle model's twist v* = s,
//! ω* = s tan δ / L (the no-slip solution is unique: the front impulse sets ω,
//! f = I (ω* − ω) / (L cos δ), the rear one the rest of the linear momentum). As for the
//! differential drive ([`super::dynamics`]) the demanded linear velocity is the arc's chord over
//! one step, magnitude v*·sinc(ω*Δt/2) at heading θ + ω*Δt/2, so that Rapier's explicit
//! position update follows the exact bicycle arc. Past a bound the impulses come from projected
//! Gauss–Seidel on the three constraint rows (rear x, rear y, front lateral) with the clamps, and
//! the tyres slip: the total horizontal impulse never exceeds μ m g Δt, so the lateral
//! acceleration stays within μ g.

use super::dynamics::{WheelImpulse, G_MPS2};

/// Projected Gauss–Seidel sweeps when friction limits the impulses.
const PGS_ITERS: usize = 32;

/// The car's grip constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CarGrip {
    /// Chassis mass, kg.
    pub mass_kg: f64,
    /// Moment of inertia about the rear-axle midpoint, kg·m².
    pub inertia_kgm2: f64,
    /// Wheelbase L, metres.
    pub wheelbase_m: f64,
    /// Friction coefficient μ.
    pub mu: f64,
    /// Normal load on the rear axle, N.
    pub rear_normal_n: f64,
    /// Normal load on the front wheels, N.
    pub front_normal_n: f64,
}

fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        1.0 - x * x / 6.0
    } else {
        x.sin() / x
    }
}

impl CarGrip {
    /// Grip of a car of `mass_kg` whose rear axle carries `rear_load_fraction` of the weight.
    pub fn new(
        mass_kg: f64,
        inertia_kgm2: f64,
        wheelbase_m: f64,
        mu: f64,
        rear_load_fraction: f64,
    ) -> Self {
        let w = mass_kg * G_MPS2;
        let f = rear_load_fraction.clamp(0.0, 1.0);
        CarGrip {
            mass_kg,
            inertia_kgm2,
            wheelbase_m,
            mu,
            rear_normal_n: w * f,
            front_normal_n: w * (1.0 - f),
        }
    }

    /// The impulses [rear axle, front wheel] for one step of `dt_s` (world frame), given the
    /// body pose (x, y, θ) at the rear axle, its world velocity (vx, vy, ω), the rear wheels'
    /// surface speed `surface_mps` and the steering angle `delta_rad` held over the step.
    pub fn impulses(
        &self,
        pose: (f64, f64, f64),
        vel: (f64, f64, f64),
        surface_mps: f64,
        delta_rad: f64,
        dt_s: f64,
    ) -> [WheelImpulse; 2] {
        let (x, y, th) = pose;
        let (s, c) = th.sin_cos();
        let (vbx, vby, w) = (c * vel.0 + s * vel.1, -s * vel.0 + c * vel.1, vel.2);
        let l = self.wheelbase_m;
        let (sd, cd) = delta_rad.sin_cos();
        let w_t = surface_mps * delta_rad.tan() / l;
        let h = 0.5 * w_t * dt_s;
        let k = surface_mps * sinc(h);
        let (tx, ty) = (k * h.cos(), k * h.sin());
        let (m, inertia) = (self.mass_kg, self.inertia_kgm2);
        // The no-slip solution (cos δ > 0: |δ| < 90° by validation).
        let mut f = inertia * (w_t - w) / (l * cd);
        let mut jr = [m * (tx - vbx) + f * sd, m * (ty - vby) - f * cd];
        let lim_r = (self.mu * self.rear_normal_n * dt_s).max(0.0);
        let lim_f = (self.mu * self.front_normal_n * dt_s).max(0.0);
        let clamp_r = |v: [f64; 2]| {
            let n = v[0].hypot(v[1]);
            if n > lim_r && n > 0.0 {
                [v[0] * lim_r / n, v[1] * lim_r / n]
            } else {
                v
            }
        };
        let over = jr[0].hypot(jr[1]) > lim_r || f.abs() > lim_f;
        if over {
            jr = clamp_r(jr);
            f = f.clamp(-lim_f, lim_f);
            // Front lateral velocity the no-slip twist gives (≈ 0, O(Δt) from the chord).
            let u_t = -sd * tx + cd * (ty + w_t * l);
            let k_f = 1.0 / m + (l * cd).powi(2) / inertia;
            for _ in 0..PGS_ITERS {
                let post = |jr: [f64; 2], f: f64| {
                    (
                        vbx + (jr[0] - f * sd) / m,
                        vby + (jr[1] + f * cd) / m,
                        w + l * f * cd / inertia,
                    )
                };
                let (ux, uy, _) = post(jr, f);
                jr = clamp_r([jr[0] + m * (tx - ux), jr[1] + m * (ty - uy)]);
                let (ux, uy, uw) = post(jr, f);
                let u = -sd * ux + cd * (uy + uw * l);
                f = (f + (u_t - u) / k_f).clamp(-lim_f, lim_f);
            }
        }
        let slip_r = jr[0].hypot(jr[1]) >= lim_r * (1.0 - 1e-9);
        let slip_f = f.abs() >= lim_f * (1.0 - 1e-9);
        // Body → world.
        let world = |bx: f64, by: f64| (c * bx - s * by, s * bx + c * by);
        let (fx, fy) = (-f * sd, f * cd);
        [
            WheelImpulse {
                impulse: world(jr[0], jr[1]),
                point: (x, y),
                slipping: over && slip_r,
            },
            WheelImpulse {
                impulse: world(fx, fy),
                point: (x + c * l, y + s * l),
                slipping: over && slip_f,
            },
        ]
    }
}

#[cfg(test)]
#[path = "car_dynamics_tests.rs"]
mod tests;
