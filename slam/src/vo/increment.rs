//! The body-frame motion of one encoder window and its covariance (thesis Eq 2.23–2.30, 5.4–5.6).
//!
//! Wheel arc lengths Δs_l = r ω_l Δt, Δs_r = r ω_r Δt (ω from the measured RPM). Then
//! Δs = (Δs_r + Δs_l)/2, Δθ = (Δs_r − Δs_l)/l (Eq 2.26) and the exact arc (Eq 2.30) in the body
//! frame of the window's start: δx = Δs·sin Δθ/Δθ, δy = Δs·(1 − cos Δθ)/Δθ (series near Δθ = 0).
//! Each wheel's measured speed has noise σ_rpm, so Q = J diag(σ_s², σ_s²) Jᵀ with σ_s = r·σ_ω·Δt.

use nalgebra::{Matrix3, Matrix3x2, Vector3};

/// Arc-length increment in the body frame for wheel arcs `dsl`, `dsr` and track `track_m`,
/// with its Jacobian with respect to (Δs_l, Δs_r).
pub fn arc_increment(dsl: f64, dsr: f64, track_m: f64) -> (Vector3<f64>, Matrix3x2<f64>) {
    let ds = 0.5 * (dsl + dsr);
    let dth = (dsr - dsl) / track_m;
    let (a, b, da, db) = if dth.abs() < 1e-4 {
        let t2 = dth * dth;
        // a = sinθ/θ, b = (1 − cosθ)/θ and their derivatives, by series.
        (
            1.0 - t2 / 6.0,
            dth / 2.0 - dth * t2 / 24.0,
            -dth / 3.0 + dth * t2 / 30.0,
            0.5 - t2 / 8.0,
        )
    } else {
        let (s, c) = dth.sin_cos();
        (
            s / dth,
            (1.0 - c) / dth,
            (dth * c - s) / (dth * dth),
            (dth * s - (1.0 - c)) / (dth * dth),
        )
    };
    let u = Vector3::new(ds * a, ds * b, dth);
    // d(δx, δy, δθ)/d(Δs, Δθ)
    let j_sth = nalgebra::Matrix3x2::new(a, ds * da, b, ds * db, 0.0, 1.0);
    // d(Δs, Δθ)/d(Δs_l, Δs_r)
    let j_lr = nalgebra::Matrix2::new(0.5, 0.5, -1.0 / track_m, 1.0 / track_m);
    (u, j_sth * j_lr)
}

/// Increment and covariance of one encoder window.
pub fn wheel_increment(
    left_rpm: f64,
    right_rpm: f64,
    dt_s: f64,
    wheel_radius_m: f64,
    track_m: f64,
    sigma_rpm: f64,
) -> (Vector3<f64>, Matrix3<f64>) {
    let k = wheel_radius_m * std::f64::consts::TAU / 60.0 * dt_s;
    let (u, j) = arc_increment(left_rpm * k, right_rpm * k, track_m);
    let sigma_s = sigma_rpm * k;
    let q = j * j.transpose() * (sigma_s * sigma_s);
    (u, q)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobian_matches_finite_differences() {
        for &(l, r) in &[
            (0.0084, 0.0084),
            (0.0084, 0.0090),
            (-0.005, 0.005),
            (0.01, -0.002),
            (0.0, 1e-7),
        ] {
            let (_, j) = arc_increment(l, r, 0.2);
            let h = 1e-7;
            let dl = (arc_increment(l + h, r, 0.2).0 - arc_increment(l - h, r, 0.2).0) / (2.0 * h);
            let dr = (arc_increment(l, r + h, 0.2).0 - arc_increment(l, r - h, 0.2).0) / (2.0 * h);
            assert!(
                (dl - j.column(0)).norm() < 1e-7,
                "{l} {r}: {dl} vs {}",
                j.column(0)
            );
            assert!((dr - j.column(1)).norm() < 1e-7);
        }
    }

    #[test]
    fn exact_arc_and_special_cases() {
        // Straight: δ = (Δs, 0, 0).
        let (u, _) = arc_increment(0.1, 0.1, 0.2);
        assert!((u - Vector3::new(0.1, 0.0, 0.0)).norm() < 1e-15);
        // In place: no translation, Δθ = 2Δs/l.
        let (u, _) = arc_increment(-0.05, 0.05, 0.2);
        assert!(u.x.abs() < 1e-15 && u.y.abs() < 1e-15 && (u.z - 0.5).abs() < 1e-15);
        // Quarter circle of radius R = 0.5 m: centre wheel arc R·π/2.
        let (rr, track) = (0.5, 0.2);
        let th = std::f64::consts::FRAC_PI_2;
        let (u, _) = arc_increment((rr - track / 2.0) * th, (rr + track / 2.0) * th, track);
        assert!((u - Vector3::new(rr, rr, th)).norm() < 1e-12, "{u}");
    }
}
