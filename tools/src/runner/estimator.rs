//! The one small trait through which the runner drives any estimator, so a user can put their own
//! SLAM under test. The project's VSLAM is one implementation, an odometry-only baseline another.

use nalgebra::{Matrix3, Vector3};
use slam::vo::{Frame, Status, Vslam, VslamConfig};
use slam::Calibration;

/// What an estimator reports after a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Body pose (x, y, θ) in the estimator's map frame (which starts at the first pose).
    pub pose: Vector3<f64>,
    /// Its covariance (zeros if the estimator has none).
    pub cov: Matrix3<f64>,
    /// False when the estimator lost tracking at this frame (it must still report a pose).
    pub tracking: bool,
    /// Whether the estimator treated this frame as a keyframe.
    pub keyframe: bool,
    /// Its dead reckoning from the encoder readings alone (map frame), if it keeps one: what a
    /// `Navigate` step `on: Odometry` steers on.
    pub odometry: Option<Vector3<f64>>,
}

/// An estimator under test: frames in; pose, covariance and status out.
pub trait Estimator {
    /// A short name for tables and files.
    fn name(&self) -> &str;
    /// Consumes one frame.
    fn process(&mut self, frame: &Frame<'_>) -> Estimate;
    /// Whether the estimator uses the right image of a stereo rig (the runner renders it only
    /// then).
    fn wants_right_image(&self) -> bool {
        false
    }
    /// Whether the estimator will use the image of the next frame, which brings these encoder
    /// windows (the runner renders a frame only when some estimator needs it). The default,
    /// true, is always safe.
    fn wants_image(&self, _wheels: &[slam::vo::WheelReading]) -> bool {
        true
    }
    /// Called once after the last frame, with that frame's image: an estimator may make it a
    /// final keyframe (the project's VSLAM does when closing loops, so a run that ends mid-turn
    /// still offers its last view).
    fn end_of_sequence(&mut self, _last_image: Option<&slam::GrayImage>) {}
    /// The final trajectory (one pose per processed frame) if the estimator revises the past
    /// (e.g. after loop closure); `None` means the per-frame estimates are final.
    fn final_trajectory(&mut self) -> Option<Vec<Vector3<f64>>> {
        None
    }
    /// The estimator's map (landmarks in the map frame) at the end of the run; empty when it
    /// keeps none.
    fn map(&self) -> Vec<slam::vo::loops::MapPoint> {
        Vec::new()
    }
}

/// The project's VSLAM, also exposing its odometry and VO estimates per frame.
pub struct VslamEstimator {
    inner: Vslam,
    /// Per-frame results, in order.
    pub results: Vec<slam::vo::FrameResult>,
}

impl VslamEstimator {
    /// Wraps a configured VSLAM; with a vocabulary, loops are closed.
    pub fn new(
        cfg: VslamConfig,
        cal: Calibration,
        vocabulary: Option<slam::place::Vocabulary>,
    ) -> Result<Self, slam::SlamError> {
        let mut inner = Vslam::new(cfg, cal)?;
        if let Some(v) = vocabulary {
            inner = inner.with_vocabulary(v)?;
        }
        Ok(VslamEstimator {
            inner,
            results: Vec::new(),
        })
    }

    /// Loop candidates the VSLAM refused, by reason.
    pub fn loop_rejections(&self) -> slam::vo::loops::Rejections {
        self.inner.loop_rejections()
    }

    /// Adds a stereo rig for the stereo translation scale.
    pub fn with_stereo(mut self, stereo: slam::vo::stereo_scale::StereoScale) -> Self {
        self.inner = self.inner.with_stereo(stereo);
        self
    }

    /// The VSLAM's stereo rig, if any.
    pub fn stereo(&self) -> Option<&slam::vo::stereo_scale::StereoScale> {
        self.inner.stereo()
    }

    /// The loops the VSLAM closed.
    pub fn loops(&self) -> &[slam::vo::loops::LoopEvent] {
        self.inner.loops()
    }

    /// The wrapped VSLAM.
    pub fn vslam(&self) -> &Vslam {
        &self.inner
    }
}

impl Estimator for VslamEstimator {
    fn name(&self) -> &str {
        "vslam"
    }

    fn wants_right_image(&self) -> bool {
        self.inner.config().scale == slam::vo::stereo_scale::ScaleSource::Stereo
            && self.inner.stereo().is_some()
    }

    fn wants_image(&self, wheels: &[slam::vo::WheelReading]) -> bool {
        self.inner.needs_image(wheels)
    }

    fn end_of_sequence(&mut self, last_image: Option<&slam::GrayImage>) {
        self.inner.end_of_sequence(last_image);
    }

    fn process(&mut self, frame: &Frame<'_>) -> Estimate {
        let r = self.inner.process(frame);
        self.results.push(r);
        Estimate {
            pose: r.pose,
            cov: r.cov,
            tracking: !matches!(r.status, Status::Lost(_)),
            keyframe: r.keyframe,
            odometry: Some(r.odometry),
        }
    }

    fn map(&self) -> Vec<slam::vo::loops::MapPoint> {
        self.inner
            .loop_closer()
            .map(|l| l.map(&self.inner.config().mount))
            .unwrap_or_default()
    }

    fn final_trajectory(&mut self) -> Option<Vec<Vector3<f64>>> {
        // The VO graph's trajectory is the thesis's VO path even before a loop closes.
        let vo_graph = self.inner.config().loop_closure.enabled
            && self.inner.config().loop_closure.odometry == slam::vo::loops::GraphOdometry::Vo;
        if self.inner.loops().is_empty() && !vo_graph {
            None
        } else {
            Some(self.inner.trajectory())
        }
    }
}

/// Dead reckoning only: the baseline every visual estimator must beat.
pub struct OdometryEstimator {
    inner: Vslam,
}

impl OdometryEstimator {
    /// Odometry with the given robot geometry and encoder σ (vision off).
    pub fn new(mut cfg: VslamConfig, cal: Calibration) -> Result<Self, slam::SlamError> {
        cfg.fuse = false;
        Ok(OdometryEstimator {
            inner: Vslam::new(cfg, cal)?,
        })
    }
}

impl Estimator for OdometryEstimator {
    fn name(&self) -> &str {
        "odometry"
    }

    fn wants_image(&self, _wheels: &[slam::vo::WheelReading]) -> bool {
        false
    }

    fn process(&mut self, frame: &Frame<'_>) -> Estimate {
        let no_image = Frame {
            image: None,
            ..*frame
        };
        let r = self.inner.process(&no_image);
        Estimate {
            pose: r.odometry,
            cov: r.odometry_cov,
            tracking: true,
            keyframe: r.keyframe,
            odometry: Some(r.odometry),
        }
    }
}
