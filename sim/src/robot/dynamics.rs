//! Wheel–floor slip model: bounded traction and lateral-grip impulses on the Rapier chassis.
//!
//! Each physics step the wheels (at body points p_L = (0, +l_r/2), p_R = (0, −l_r/2)) try to
//! make the chassis move with the twist their surface speeds s_L, s_R demand (Eq 2.26:
//! v* = (s_L + s_R)/2, ω* = (s_R − s_L)/l_r, no lateral motion). The impulse J_i that each
//! contact may transmit is bounded by the friction circle |J_i| ≤ μ N_i Δt, N_i being the wheel's
//! share of the weight. If the bound is not reached the body gets exactly the demanded twist;
//! otherwise the impulses are found by projected Gauss–Seidel on the two contacts and the
//! wheels slip (their encoders keep counting the true wheel rotation). Walls then stop the
//! body in Rapier's contact solver.
//!
//! So that Rapier's explicit position update (x += v Δt, θ += ω Δt) follows the exact arc of
//! Eq 2.30, the demanded linear velocity is the arc's chord over one step: magnitude
//! v*·sinc(ω*Δt/2) at heading θ + ω*Δt/2.

/// Gravitational acceleration, m/s².
pub const G_MPS2: f64 = 9.80665;

/// Projected Gauss–Seidel sweeps when friction limits the impulses.
const PGS_ITERS: usize = 24;

/// The slip model's constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipModel {
    /// Chassis mass, kg.
    pub mass_kg: f64,
    /// Chassis moment of inertia about the axle midpoint, kg·m².
    pub inertia_kgm2: f64,
    /// Half the track, metres.
    pub half_track_m: f64,
    /// Friction coefficient μ.
    pub mu: f64,
    /// Normal load on each drive wheel, N.
    pub normal_n: f64,
}

/// The impulse one wheel transmits in a step (world frame).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelImpulse {
    /// Impulse, N·s, world frame.
    pub impulse: (f64, f64),
    /// Contact point, metres, world frame.
    pub point: (f64, f64),
    /// True when the friction bound was reached (the wheel slips).
    pub slipping: bool,
}

fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        1.0 - x * x / 6.0
    } else {
        x.sin() / x
    }
}

impl SlipModel {
    /// A model with the weight share N = m g · `load_fraction` / 2 on each drive wheel.
    pub fn new(mass_kg: f64, inertia_kgm2: f64, track_m: f64, mu: f64, load_fraction: f64) -> Self {
        SlipModel {
            mass_kg,
            inertia_kgm2,
            half_track_m: 0.5 * track_m,
            mu,
            normal_n: 0.5 * mass_kg * G_MPS2 * load_fraction,
        }
    }

    /// The wheel impulses [left, right] for one step of `dt_s`, given the body pose
    /// (x, y, θ), its world velocity (vx, vy, ω) and the wheel surface speeds (m/s).
    pub fn impulses(
        &self,
        pose: (f64, f64, f64),
        vel: (f64, f64, f64),
        surface_mps: (f64, f64),
        dt_s: f64,
    ) -> [WheelImpulse; 2] {
        let (x, y, th) = pose;
        let (s, c) = th.sin_cos();
        // Current twist in the body frame.
        let vbx = c * vel.0 + s * vel.1;
        let vby = -s * vel.0 + c * vel.1;
        let w = vel.2;
        // Demanded twist (chord-corrected, see module docs).
        let b = self.half_track_m;
        let v_f = 0.5 * (surface_mps.0 + surface_mps.1);
        let w_t = (surface_mps.1 - surface_mps.0) / (2.0 * b);
        let h = 0.5 * w_t * dt_s;
        let (sh, ch) = h.sin_cos();
        let k = v_f * sinc(h);
        let (tx, ty) = (k * ch, k * sh);
        let m = self.mass_kg;
        let inertia = self.inertia_kgm2;
        let ys = [b, -b];
        // Unconstrained exact split.
        let (dx, dy, dw) = (tx - vbx, ty - vby, w_t - w);
        let mut j = [
            [0.5 * (m * dx - inertia * dw / b), 0.5 * m * dy],
            [0.5 * (m * dx + inertia * dw / b), 0.5 * m * dy],
        ];
        let limit = (self.mu * self.normal_n * dt_s).max(0.0);
        let over = |v: [f64; 2]| v[0].hypot(v[1]) > limit;
        let mut slipping = [over(j[0]), over(j[1])];
        if slipping[0] || slipping[1] {
            let clamp = |v: [f64; 2]| {
                let n = v[0].hypot(v[1]);
                if n > limit && n > 0.0 {
                    [v[0] * limit / n, v[1] * limit / n]
                } else {
                    v
                }
            };
            j = [clamp(j[0]), clamp(j[1])];
            for _ in 0..PGS_ITERS {
                for i in 0..2 {
                    let jx = j[0][0] + j[1][0];
                    let jy = j[0][1] + j[1][1];
                    let wz = -(ys[0] * j[0][0] + ys[1] * j[1][0]);
                    let (ux, uy) = (vbx + jx / m - (w + wz / inertia) * ys[i], vby + jy / m);
                    let (ex, ey) = (tx - w_t * ys[i] - ux, ty - uy);
                    let kx = 1.0 / m + ys[i] * ys[i] / inertia;
                    let ky = 1.0 / m;
                    j[i] = clamp([j[i][0] + ex / kx, j[i][1] + ey / ky]);
                }
            }
            slipping = [
                j[0][0].hypot(j[0][1]) >= limit * (1.0 - 1e-9),
                j[1][0].hypot(j[1][1]) >= limit * (1.0 - 1e-9),
            ];
        }
        let mut out = [WheelImpulse::default(); 2];
        for i in 0..2 {
            out[i] = WheelImpulse {
                impulse: (c * j[i][0] - s * j[i][1], s * j[i][0] + c * j[i][1]),
                point: (x - s * ys[i], y + c * ys[i]),
                slipping: slipping[i],
            };
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn apply(
        model: &SlipModel,
        th: f64,
        vel: (f64, f64, f64),
        imp: &[WheelImpulse; 2],
    ) -> (f64, f64, f64) {
        let (mut vx, mut vy, mut w) = vel;
        for wi in imp {
            vx += wi.impulse.0 / model.mass_kg;
            vy += wi.impulse.1 / model.mass_kg;
            let (rx, ry) = (wi.point.0, wi.point.1);
            w += (rx * wi.impulse.1 - ry * wi.impulse.0) / model.inertia_kgm2;
        }
        let _ = th;
        (vx, vy, w)
    }

    #[test]
    fn high_friction_reaches_demanded_twist_exactly() {
        let m = SlipModel::new(1.5, 0.0108, 0.2, 1e6, 0.8);
        let th = 0.7;
        let dt = 0.005;
        let imp = m.impulses((0.0, 0.0, th), (0.01, -0.02, 0.3), (0.05, 0.09), dt);
        let (vx, vy, w) = apply(&m, th, (0.01, -0.02, 0.3), &imp);
        assert!(!imp[0].slipping && !imp[1].slipping);
        // v* = 0.07 m/s, ω* = 0.2 rad/s; chord over one step: heading θ + ω*Δt/2, |v| = v* sinc.
        let h: f64 = 0.2 * dt / 2.0;
        let k = 0.07 * h.sin() / h;
        assert!((vx - k * (th + h).cos()).abs() < 1e-12 && (vy - k * (th + h).sin()).abs() < 1e-12);
        assert!((w - 0.2).abs() < 1e-12);
        // Euler with this velocity lands exactly on the Eq 2.30 arc.
        let exact = crate::robot::kinematics::arc_update(
            crate::robot::Pose2 {
                x_m: 0.0,
                y_m: 0.0,
                theta_rad: th,
            },
            0.05 * dt,
            0.09 * dt,
            0.2,
        );
        assert!((vx * dt - exact.x_m).abs() < 1e-15 && (vy * dt - exact.y_m).abs() < 1e-15);
    }

    #[test]
    fn low_friction_bounds_each_wheel_impulse() {
        let m = SlipModel::new(1.5, 0.0108, 0.2, 0.05, 0.8);
        let dt = 0.005;
        let imp = m.impulses((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (2.0, 2.0), dt);
        let lim = 0.05 * m.normal_n * dt;
        for wi in &imp {
            assert!(wi.slipping);
            assert!((wi.impulse.0.hypot(wi.impulse.1) - lim).abs() < 1e-12);
            assert!(wi.impulse.0 > 0.0);
        }
    }
}
