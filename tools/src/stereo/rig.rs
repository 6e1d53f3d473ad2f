//! The stereo rig glue: a scenario's rig rectified from what a calibrated robot knows (its R, t
//! and both calibrations, Eq 4.108–4.116) and its stereo pairs taken from the frame source.

use anyhow::{anyhow, bail, Context, Result};
use nalgebra::Isometry3;
use sim::render::RenderedFrame;
use sim::spec::scenario::Scenario;
use sim::stereo_rig::StereoRig;
use slam::stereo::{rectify_rig, RectifiedRig};

use crate::bridge::rig_calibration;
use crate::source::Twin;

/// Rectifies a scenario's rig (Eq 4.108–4.116).
pub fn rectify_scenario(s: &Scenario) -> Result<RectifiedRig> {
    let c = rig_calibration(s)?;
    rectify_rig(&c.left, &c.right, &c.r, &c.t).context("rectifying the rig")
}

/// One rendered stereo frame with its ground truth.
#[derive(Debug, Clone)]
pub struct StereoFrame {
    /// Frame index.
    pub index: u64,
    /// Pose of the left optical frame in the world (truth).
    pub w_t_cl: Isometry3<f64>,
    /// Left image and depth.
    pub left: RenderedFrame,
    /// Right image and depth.
    pub right: RenderedFrame,
}

/// Simulates the scenario and renders the stereo pairs of the requested frames (sorted, unique)
/// from the frame source ([`Twin`] with its right camera, rendering only those frames); errors
/// for a scenario without a rig or a frame past the end of the motion.
pub fn render_frames(s: &Scenario, frames: &[u64]) -> Result<Vec<StereoFrame>> {
    if StereoRig::of(&s.camera).is_none() {
        bail!("{}: the scenario has no camera.stereo rig", s.origin);
    }
    let mut wanted: Vec<u64> = frames.to_vec();
    wanted.sort_unstable();
    wanted.dedup();
    let mut twin = Twin::new(s.clone(), true)?.with_right_camera()?;
    let mut out = Vec::new();
    for &n in &wanted {
        let f = loop {
            let f = twin
                .next_frame_if(|tick| tick.index == n)?
                .ok_or_else(|| anyhow!("frame {n} is past the end of the scenario"))?;
            if f.tick.index == n {
                break f;
            }
        };
        let (Some(left), Some(right)) = (f.image, f.right) else {
            bail!("frame {n}: the frame source rendered no stereo pair");
        };
        out.push(StereoFrame {
            index: n,
            w_t_cl: f.w_t_c,
            left,
            right,
        });
    }
    Ok(out)
}
