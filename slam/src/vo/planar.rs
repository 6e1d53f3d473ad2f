//! Encoder-constrained rotation refinement for a ground robot.
//!
//! For a differential-drive robot the body motion between two keyframes is planar: (δx, δy, δθ).
//! The encoders measure the translation well over a short step, the heading less well; vision
//! measures the heading well but, near pure rotation, a free two-view fit attributes the parallax
//! of the camera's offset from the axle to rotation and biases the heading (a camera 5 cm ahead
//! of the axle moves ~1 cm sideways in a 12° in-place turn: ~0.6° of false rotation at 1 m).
//! Here the body translation is taken from the encoders, the camera motion follows exactly from
//! the mount (c1_T_c2 = c_T_b · b1_T_b2 · b_T_c), and only δθ is estimated: the value minimizing
//! the robust sum of Sampson epipolar errors of E(δθ) = [t(δθ)]× R(δθ) over the inlier matches.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector2, Vector3};

use super::extrinsics::CameraMount;

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The essential matrix (X_2 = R X_1 + t convention) of a planar body motion seen by the mounted camera.
pub fn essential_of_body_motion(
    mount: &CameraMount,
    dx: f64,
    dy: f64,
    dtheta: f64,
) -> Matrix3<f64> {
    let b_t_c = mount.b_t_c();
    let b1_t_b2 = Isometry3::from_parts(
        Translation3::new(dx, dy, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), dtheta),
    );
    let c2_t_c1 = (b_t_c.inverse() * b1_t_b2 * b_t_c).inverse();
    let r = c2_t_c1.rotation.to_rotation_matrix().into_inner();
    skew(&c2_t_c1.translation.vector) * r
}

/// Robust Sampson cost of E over normalized correspondences (each term capped at `cap`).
pub fn sampson_cost(e: &Matrix3<f64>, x1: &[Vector2<f64>], x2: &[Vector2<f64>], cap: f64) -> f64 {
    x1.iter()
        .zip(x2)
        .map(|(a, b)| {
            let (p1, p2) = (a.push(1.0), b.push(1.0));
            let ex1 = e * p1;
            let etx2 = e.transpose() * p2;
            let num = p2.dot(&ex1);
            let den = ex1.x * ex1.x + ex1.y * ex1.y + etx2.x * etx2.x + etx2.y * etx2.y;
            if den > 0.0 {
                (num * num / den).min(cap)
            } else {
                cap
            }
        })
        .sum()
}

/// The heading change in [θ0 − half_range, θ0 + half_range] that best explains the matches given
/// the encoder translation (golden-section search on the robust Sampson cost).
#[allow(clippy::too_many_arguments)]
pub fn refine_heading(
    mount: &CameraMount,
    dx: f64,
    dy: f64,
    theta0: f64,
    half_range: f64,
    x1: &[Vector2<f64>],
    x2: &[Vector2<f64>],
    cap: f64,
) -> f64 {
    let f = |th: f64| sampson_cost(&essential_of_body_motion(mount, dx, dy, th), x1, x2, cap);
    // Coarse scan first (the cost can have shallow local minima), then golden section.
    let n = 24;
    let (mut best, mut best_c) = (theta0, f64::INFINITY);
    for k in 0..=n {
        let th = theta0 - half_range + 2.0 * half_range * k as f64 / n as f64;
        let c = f(th);
        if c < best_c {
            best_c = c;
            best = th;
        }
    }
    let step = 2.0 * half_range / n as f64;
    let (mut a, mut b) = (best - step, best + step);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..40 {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    0.5 * (a + b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_the_heading_of_an_in_place_turn_exactly() {
        let mount = CameraMount {
            x_m: 0.05,
            y_m: 0.0,
            z_m: 0.15,
            yaw_deg: 0.0,
            pitch_deg: 0.0,
        };
        let (dx, dy, th) = (0.0, 0.0, 0.21);
        let b_t_c = mount.b_t_c();
        let b1_t_b2 = Isometry3::from_parts(
            Translation3::new(dx, dy, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), th),
        );
        let c2_t_c1 = (b_t_c.inverse() * b1_t_b2 * b_t_c).inverse();
        let mut x1 = Vec::new();
        let mut x2 = Vec::new();
        for i in 0..60 {
            let p = Vector3::new(
                -0.6 + 0.02 * i as f64,
                -0.1 + 0.005 * (i % 7) as f64,
                0.8 + 0.01 * (i % 5) as f64,
            );
            let q = c2_t_c1 * nalgebra::Point3::from(p);
            x1.push(Vector2::new(p.x / p.z, p.y / p.z));
            x2.push(Vector2::new(q.x / q.z, q.y / q.z));
        }
        let est = refine_heading(&mount, dx, dy, 0.2, 0.05, &x1, &x2, 1e-4);
        assert!((est - th).abs() < 1e-7, "{est} vs {th}");
    }
}
