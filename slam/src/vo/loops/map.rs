//! The map (thesis §1.1, Fig 36): the landmarks the loop closer keeps for each keyframe,
//! placed in the map frame with the keyframe's current (optimized) pose.
//!
//! A landmark is stored in its keyframe's optical frame (`p_c`, camera x right, y down,
//! z forward; see [`super::super::landmarks`]). With the keyframe's body pose `m_T_b = (x, y, θ)`
//! in the map frame (the start pose; x forward, y left, z up; the body origin on the floor) and
//! the camera mount `b_T_c`, its map position is `p_m = m_T_b · b_T_c · p_c`. After a loop the
//! graph moves the keyframes, and with them their landmarks.

use nalgebra::{Point3, Vector3};

use super::{KeyframeId, LoopCloser};
use crate::vo::extrinsics::CameraMount;
use crate::vo::landmarks::body_isometry;

/// One landmark of the map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapPoint {
    /// Position in the map frame, metres.
    pub p_m: Vector3<f64>,
    /// The keyframe that holds it.
    pub keyframe: KeyframeId,
    /// σ of its distance along the keyframe's ray, metres.
    pub sigma_depth_m: f64,
}

impl LoopCloser {
    /// Every stored landmark in the map frame, keyframe by keyframe.
    pub fn map(&self, mount: &CameraMount) -> Vec<MapPoint> {
        let b_t_c = mount.b_t_c();
        let mut out = Vec::new();
        for (k, (node, lms)) in self.nodes.iter().zip(&self.landmarks).enumerate() {
            let m_t_c = body_isometry(node) * b_t_c;
            out.extend(lms.iter().map(|l| MapPoint {
                p_m: (m_t_c * Point3::from(l.p_c)).coords,
                keyframe: KeyframeId(k),
                sigma_depth_m: l.sigma_depth_m,
            }));
        }
        out
    }
}
