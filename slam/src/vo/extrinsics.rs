//! Camera ↔ body geometry for a ground robot, and the encoder scale of monocular VO (thesis §5.6).
//!
//! Body frame b: x forward, y left, z up, origin at the axle midpoint on the floor.
//! Camera optical frame c: x right, y down, z forward. The mount gives `b_T_c` (pose of the camera
//! in the body): translation (x, y, z) and rotation R_bc = Rz(yaw) · Ry(pitch) · R_base, where
//! R_base maps optical axes to body axes (optical z → body x, optical x → −body y, optical y → −body z).
//!
//! Two-view geometry returns the motion of camera 2 relative to camera 1 as X_2 = R X_1 + t
//! (points), i.e. the pose of camera 2 in camera 1 is c1_T_c2 = (Rᵀ, −Rᵀ t). The body motion is
//! b1_T_b2 = b_T_c · c1_T_c2 · c_T_b. Its translation is known up to the scale s of t̂:
//! b1_t_b2(s) = s·a + c with a = −R_bc Rᵀ t̂ and c = b_t_c − R_b1b2 b_t_c, and the thesis fixes the
//! scale with the encoders: s solves ‖(s·a + c)_xy‖ = d, the distance the encoders report.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Where the camera sits on the robot (the robot's design values, not ground truth).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraMount {
    /// Forward offset of the optical centre from the axle midpoint, metres.
    pub x_m: f64,
    /// Left offset, metres.
    pub y_m: f64,
    /// Height above the floor, metres.
    pub z_m: f64,
    /// Yaw about body z (positive looks left), degrees.
    pub yaw_deg: f64,
    /// Pitch (positive looks down), degrees.
    pub pitch_deg: f64,
}

impl Default for CameraMount {
    fn default() -> Self {
        CameraMount {
            x_m: 0.05,
            y_m: 0.0,
            z_m: 0.15,
            yaw_deg: 0.0,
            pitch_deg: 0.0,
        }
    }
}

/// Rotation taking optical-frame vectors to body-frame vectors for yaw = pitch = 0.
pub fn r_body_optical() -> Matrix3<f64> {
    // columns: optical x → −body y, optical y → −body z, optical z → body x
    Matrix3::new(0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0)
}

impl CameraMount {
    /// Pose of the camera in the body, b_T_c.
    pub fn b_t_c(&self) -> Isometry3<f64> {
        let yaw = Rotation3::from_axis_angle(&Vector3::z_axis(), self.yaw_deg.to_radians());
        // Positive pitch looks down: rotation about body +y by +pitch tilts body x towards −z.
        let pitch = Rotation3::from_axis_angle(&Vector3::y_axis(), self.pitch_deg.to_radians());
        let r = yaw.matrix() * pitch.matrix() * r_body_optical();
        let q = UnitQuaternion::from_matrix(&r);
        Isometry3::from_parts(Translation3::new(self.x_m, self.y_m, self.z_m), q)
    }
}

/// A planar body motion between two keyframes, in the frame of the first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarMotion {
    /// Forward displacement, metres.
    pub dx_m: f64,
    /// Leftward displacement, metres.
    pub dy_m: f64,
    /// Heading change, radians.
    pub dtheta_rad: f64,
    /// Out-of-plane residual of the rotation (angle between R_b1b2's z axis and body z), radians:
    /// large values mean the visual estimate is not a ground-robot motion and should be distrusted.
    pub tilt_rad: f64,
}

/// Converts a camera relative motion (X_2 = R X_1 + t̂, unit t̂) into the planar body motion,
/// with the translation scale chosen so that the planar distance equals `encoder_distance_m`.
/// Returns `None` when the best scale is negative or not finite (the visual translation points
/// against the encoders).
pub fn body_motion_from_camera(
    mount: &CameraMount,
    r_c2c1: &Matrix3<f64>,
    t_unit: &Vector3<f64>,
    encoder_distance_m: f64,
) -> Option<PlanarMotion> {
    let b_t_c = mount.b_t_c();
    let r_bc = b_t_c.rotation.to_rotation_matrix().into_inner();
    let p_bc = b_t_c.translation.vector;
    // Pose of camera 2 in camera 1.
    let r_c1c2 = r_c2c1.transpose();
    let r_b1b2 = r_bc * r_c1c2 * r_bc.transpose();
    let a = -(r_bc * r_c1c2 * t_unit);
    let c = p_bc - r_b1b2 * p_bc;
    // Solve |s a_xy + c_xy|² = d² for the largest root s ≥ 0.
    let (ax, ay, cx, cy) = (a.x, a.y, c.x, c.y);
    let qa = ax * ax + ay * ay;
    let qb = 2.0 * (ax * cx + ay * cy);
    let qc = cx * cx + cy * cy - encoder_distance_m * encoder_distance_m;
    let s = if qa < 1e-12 {
        0.0
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        // No exact root (noise, or an in-place turn where d ≈ 0): take the scale that comes
        // closest, the vertex of the quadratic.
        let s = if disc < 0.0 {
            -qb / (2.0 * qa)
        } else {
            (-qb + disc.sqrt()) / (2.0 * qa)
        };
        if !s.is_finite() || s < 0.0 {
            return None;
        }
        s
    };
    let t_b = a * s + c;
    let dtheta = r_b1b2[(1, 0)].atan2(r_b1b2[(0, 0)]);
    let tilt = r_b1b2[(2, 2)].clamp(-1.0, 1.0).acos();
    Some(PlanarMotion {
        dx_m: t_b.x,
        dy_m: t_b.y,
        dtheta_rad: dtheta,
        tilt_rad: tilt,
    })
}

/// A mount off the axle, yawed and pitched: the test fixture of the extrinsics-dependent tests.
#[cfg(test)]
pub(crate) fn test_mount() -> CameraMount {
    CameraMount {
        x_m: 0.07,
        y_m: 0.01,
        z_m: 0.15,
        yaw_deg: 5.0,
        pitch_deg: 8.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Camera motion X_2 = R X_1 + t produced by a known planar body motion, then inverted.
    fn camera_motion(
        mount: &CameraMount,
        dx: f64,
        dy: f64,
        dth: f64,
    ) -> (Matrix3<f64>, Vector3<f64>) {
        let b_t_c = mount.b_t_c();
        let b1_t_b2 = Isometry3::from_parts(
            Translation3::new(dx, dy, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), dth),
        );
        let c1_t_c2 = b_t_c.inverse() * b1_t_b2 * b_t_c;
        // X_1 = c1_T_c2 X_2  ⇒  X_2 = c2_T_c1 X_1
        let c2_t_c1 = c1_t_c2.inverse();
        (
            c2_t_c1.rotation.to_rotation_matrix().into_inner(),
            c2_t_c1.translation.vector,
        )
    }

    #[test]
    fn recovers_planar_motion_exactly() {
        let mount = test_mount();
        for &(dx, dy, dth) in &[
            (0.084, 0.0, 0.0),
            (0.05, 0.01, 0.2),
            (0.0, 0.0, 0.5),
            (0.1, -0.02, -0.3),
        ] {
            let (r, t) = camera_motion(&mount, dx, dy, dth);
            let n = t.norm();
            let t_unit = if n > 0.0 { t / n } else { t };
            let d = (dx * dx + dy * dy).sqrt();
            let m = body_motion_from_camera(&mount, &r, &t_unit, d).expect("scale");
            assert!((m.dx_m - dx).abs() < 1e-12, "dx {} vs {}", m.dx_m, dx);
            assert!((m.dy_m - dy).abs() < 1e-12, "dy {} vs {}", m.dy_m, dy);
            assert!((m.dtheta_rad - dth).abs() < 1e-12);
            assert!(m.tilt_rad < 1e-7);
        }
    }

    #[test]
    fn optical_axis_looks_forward() {
        let m = CameraMount::default();
        let z_body = m.b_t_c().rotation * Vector3::z();
        assert!((z_body - Vector3::x()).norm() < 1e-12);
        let down = CameraMount {
            pitch_deg: 10.0,
            ..m
        }
        .b_t_c()
        .rotation
            * Vector3::z();
        assert!(down.z < 0.0, "positive pitch looks down");
    }
}
