//! The simulated stereo rig (thesis §1.1 Figure 2: a stereo camera mimicked by two webcams side
//! by side, never perfectly aligned, so rectification is needed — §4.3.3).
//!
//! Frames: the left camera is the scenario's camera (`camera:` section, pose `w_T_cl` from
//! [`crate::camera_model::camera_pose_in_world`]). The right camera's pose in the left optical
//! frame (x right, y down, z forward) is `cl_T_cr = (R_lr, p_lr)` with
//! `p_lr = (baseline + dx, dy, dz)` and `R_lr = Rx(pitch) · Ry(yaw) · Rz(roll)`; hence
//! `w_T_cr = w_T_cl · cl_T_cr`. In the SLAM's rig convention (points, camera 2 from camera 1)
//! `X_r = R X_l + t` with `R = R_lrᵀ`, `t = −R_lrᵀ p_lr` ([`StereoRig::rig_r_t`]).
//!
//! The right image is rendered by its own [`Renderer`] with an independent pixel-noise seed
//! ([`right_noise_seed`]), so adding the rig changes nothing in the left image.

use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::render::{RenderError, RenderedFrame, Renderer};
use crate::spec::camera::{CameraSpec, StereoRigSpec};
use crate::spec::world::WorldSpec;

/// The right camera as a full camera description: the rig's intrinsics and distortion where
/// given, everything else (size, rate, mount, noise, vignetting) the left camera's. Its own
/// `stereo` is `None`.
pub fn right_camera_spec(left: &CameraSpec, rig: &StereoRigSpec) -> CameraSpec {
    let mut c = left.clone();
    c.fx = rig.fx.unwrap_or(left.fx);
    c.fy = rig.fy.unwrap_or(left.fy);
    c.cx = rig.cx.unwrap_or(left.cx);
    c.cy = rig.cy.unwrap_or(left.cy);
    c.k1 = rig.k1.unwrap_or(left.k1);
    c.k2 = rig.k2.unwrap_or(left.k2);
    c.p1 = rig.p1.unwrap_or(left.p1);
    c.p2 = rig.p2.unwrap_or(left.p2);
    c.k3 = rig.k3.unwrap_or(left.k3);
    c.stereo = None;
    c
}

/// Pose of the right optical frame in the left optical frame, `cl_T_cr`.
pub fn left_t_right(rig: &StereoRigSpec) -> Isometry3<f64> {
    let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), rig.pitch_deg.to_radians());
    let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), rig.yaw_deg.to_radians());
    let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), rig.roll_deg.to_radians());
    let r_lr = rx * ry * rz;
    Isometry3::from_parts(
        Translation3::new(rig.baseline_m + rig.dx_m, rig.dy_m, rig.dz_m),
        UnitQuaternion::from_rotation_matrix(&r_lr),
    )
}

/// Seed of the right camera's pixel-noise stream: the scenario seed hashed with `"stereo.right"`,
/// independent of the left camera's stream.
pub fn right_noise_seed(seed: u64) -> u64 {
    let mut bytes = seed.to_le_bytes().to_vec();
    bytes.extend_from_slice(b"stereo.right");
    crate::rng::fnv1a64(&bytes)
}

/// A stereo rig: the right camera's description and its pose relative to the left camera.
#[derive(Debug, Clone)]
pub struct StereoRig {
    /// The right camera (intrinsics, distortion; size and image formation of the left).
    pub right: CameraSpec,
    /// Pose of the right optical frame in the left optical frame.
    pub cl_t_cr: Isometry3<f64>,
}

impl StereoRig {
    /// The rig of a camera section, `None` when it has no `stereo` entry.
    pub fn of(camera: &CameraSpec) -> Option<StereoRig> {
        camera.stereo.as_ref().map(|rig| StereoRig {
            right: right_camera_spec(camera, rig),
            cl_t_cr: left_t_right(rig),
        })
    }

    /// Pose of the right camera in the world given the left camera's, `w_T_cr = w_T_cl · cl_T_cr`.
    pub fn right_pose(&self, w_t_cl: &Isometry3<f64>) -> Isometry3<f64> {
        w_t_cl * self.cl_t_cr
    }

    /// The rig in the SLAM convention `X_r = R X_l + t` (metres).
    pub fn rig_r_t(&self) -> (Matrix3<f64>, Vector3<f64>) {
        let cr_t_cl = self.cl_t_cr.inverse();
        (
            cr_t_cl.rotation.to_rotation_matrix().into_inner(),
            cr_t_cl.translation.vector,
        )
    }

    /// A renderer for the right camera (its own noise stream, see [`right_noise_seed`]).
    pub fn renderer(
        &self,
        world: &WorldSpec,
        base_dir: &Path,
        seed: u64,
    ) -> Result<Renderer, RenderError> {
        Renderer::new(world, &self.right, base_dir, right_noise_seed(seed))
    }
}

/// Renders both images of a rig: the left through `left`, the right through `right` at the right
/// camera's pose.
pub fn render_pair(
    rig: &StereoRig,
    left: &Renderer,
    right: &Renderer,
    w_t_cl: &Isometry3<f64>,
    frame_index: u64,
) -> (RenderedFrame, RenderedFrame) {
    (
        left.render(w_t_cl, frame_index),
        right.render(&rig.right_pose(w_t_cl), frame_index),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rig() -> StereoRigSpec {
        ron::from_str("(baseline_m: 0.12, dy_m: 0.002, roll_deg: 0.5, pitch_deg: -0.7, yaw_deg: 0.9, fx: Some(800.0))")
            .expect("rig")
    }

    #[test]
    fn right_camera_inherits_unset_intrinsics() {
        let left: CameraSpec = ron::from_str("()").expect("camera");
        let r = right_camera_spec(&left, &rig());
        assert_eq!(r.fx, 800.0);
        assert_eq!(r.fy, left.fy);
        assert_eq!(r.k2, left.k2);
        assert!(r.stereo.is_none());
    }

    #[test]
    fn rig_convention_maps_left_points_to_right() {
        let mut left: CameraSpec = ron::from_str("()").expect("camera");
        left.stereo = Some(rig());
        let st = StereoRig::of(&left).expect("rig");
        let (r, t) = st.rig_r_t();
        // The right centre in left coordinates maps to the right origin.
        let c = st.cl_t_cr.translation.vector;
        assert!((r * c + t).norm() < 1e-15);
        assert!((c - Vector3::new(0.12, 0.002, 0.0)).norm() < 1e-15);
        // A world point seen by both cameras: X_r = R X_l + t.
        let w_t_cl = Isometry3::from_parts(
            Translation3::new(0.3, -0.2, 0.15),
            UnitQuaternion::from_euler_angles(0.1, -0.2, 0.7),
        );
        let p_w = nalgebra::Point3::new(2.0, 0.5, 0.3);
        let x_l = w_t_cl.inverse() * p_w;
        let x_r = st.right_pose(&w_t_cl).inverse() * p_w;
        assert!((x_r.coords - (r * x_l.coords + t)).norm() < 1e-14);
        // Rotation angle equals the composed misalignment (all below 1.2°).
        let ang = Rotation3::from_matrix_unchecked(r).angle().to_degrees();
        assert!(ang > 0.9 && ang < 1.3, "{ang}");
        assert_ne!(right_noise_seed(1), 1);
    }
}
