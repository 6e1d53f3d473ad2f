//! Camera translation scale → planar body distance (thesis §5.6): with the mount `b_T_c`
//! (body x forward, y left, z up; camera optical x right, y down, z forward) and the two-view
//! motion `X_2 = R X_1 + s t̂`, the body translation is
//! `t_b = −R_bc Rᵀ t̂ · s + (p_bc − R_b1b2 p_bc)` with `R_b1b2 = R_bc Rᵀ R_bcᵀ`, exactly as
//! [`crate::vo::extrinsics::body_motion_from_camera`] relates them; the distance is `‖t_b,xy‖`.

use nalgebra::{Matrix3, Vector3};

use crate::vo::extrinsics::CameraMount;

/// The vector of length `length_m` along (dx, dy); (dx, dy) itself when it is (near) zero.
pub fn along(dx: f64, dy: f64, length_m: f64) -> (f64, f64) {
    let n = (dx * dx + dy * dy).sqrt();
    if n > 1e-9 && length_m.is_finite() {
        (dx * length_m / n, dy * length_m / n)
    } else {
        (dx, dy)
    }
}

/// The planar body distance between keyframes implied by a camera translation `s t̂` (see the
/// module docs); the inverse of the scale choice of [`crate::vo::extrinsics::body_motion_from_camera`].
pub fn body_distance(
    mount: &CameraMount,
    r_c2c1: &Matrix3<f64>,
    t_unit: &Vector3<f64>,
    s: f64,
) -> f64 {
    let b_t_c = mount.b_t_c();
    let r_bc = b_t_c.rotation.to_rotation_matrix().into_inner();
    let p_bc = b_t_c.translation.vector;
    let r_c1c2 = r_c2c1.transpose();
    let r_b1b2 = r_bc * r_c1c2 * r_bc.transpose();
    let t_b = -(r_bc * r_c1c2 * t_unit) * s + (p_bc - r_b1b2 * p_bc);
    (t_b.x * t_b.x + t_b.y * t_b.y).sqrt()
}
